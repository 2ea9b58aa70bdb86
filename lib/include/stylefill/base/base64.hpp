#pragma once
// Standard base64 (RFC 4648, with '=' padding, no line breaks), via OpenSSL.

#include <string>
#include <string_view>

#include "stylefill/base/result.hpp"

namespace stylefill {

std::string base64_encode(std::string_view bytes);
// Refuses text that is not padded base64 of the standard alphabet.
Result<std::string> base64_decode(std::string_view text);

}  // namespace stylefill
