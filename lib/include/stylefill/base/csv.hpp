#pragma once
// RFC 4180 CSV: comma-separated fields, optionally in double quotes, "" for a quote
// inside quotes, quoted fields may span lines, CRLF or LF line ends. A UTF-8 byte
// order mark at the start is skipped, and so are lines that are entirely empty.

#include <string>
#include <string_view>
#include <vector>

#include "stylefill/base/result.hpp"

namespace stylefill {

// One record and the 1-based line it starts on (for messages).
struct CsvRow {
  int line = 0;
  std::vector<std::string> fields;
};

// Parses CSV text. `source` names it in errors, which carry line and column:
// an unterminated quote, text after a closing quote, a quote inside an unquoted
// field, or a NUL byte.
Result<std::vector<CsvRow>> parse_csv(std::string_view text, const std::string& source);

}  // namespace stylefill
