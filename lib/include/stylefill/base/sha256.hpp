#pragma once
// SHA-256 content hashes (OpenSSL's libcrypto), as lower-case hex.

#include <span>
#include <string>
#include <string_view>

namespace stylefill {

// Incremental SHA-256. Feed bytes with update(), then hex() once.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;

  void update(std::string_view bytes);
  void update(std::span<const unsigned char> bytes);
  // The digest as 64 lower-case hex digits. The object cannot be updated afterwards.
  // A libcrypto failure (out of memory) aborts with a message: there is no hash to return.
  std::string hex();

 private:
  void* ctx_;
};

// One-shot helper.
std::string sha256_hex(std::string_view bytes);

// Feeds `v`'s bits, little-endian, whatever the host's byte order.
void hash_double(Sha256& h, double v);

}  // namespace stylefill
