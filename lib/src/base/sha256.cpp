#include "stylefill/base/sha256.hpp"

#include <bit>
#include <cstdint>

#include <openssl/err.h>
#include <openssl/evp.h>

#include <cstdio>
#include <cstdlib>

namespace stylefill {

namespace {

// libcrypto's SHA-256 fails only when it cannot allocate (or is misused, which is a
// bug): neither leaves a hash to return, and a wrong content hash would be stored and
// compared as if it were right. So a failure ends the process with a clear message,
// in release builds as in debug ones.
void check(int ok, const char* call) {
  if (ok == 1) return;
  char why[256] = "no OpenSSL error queued";
  if (const unsigned long e = ERR_get_error()) ERR_error_string_n(e, why, sizeof why);
  std::fprintf(stderr, "stylefill: fatal: OpenSSL %s failed computing SHA-256 (%s); out of memory?\n", call, why);
  std::abort();
}

EVP_MD_CTX* context(void* ctx) { return static_cast<EVP_MD_CTX*>(ctx); }

}  // namespace

Sha256::Sha256() : ctx_(EVP_MD_CTX_new()) {
  check(ctx_ != nullptr, "EVP_MD_CTX_new");
  check(EVP_DigestInit_ex(context(ctx_), EVP_sha256(), nullptr), "EVP_DigestInit_ex");
}

Sha256::~Sha256() { EVP_MD_CTX_free(context(ctx_)); }

void Sha256::update(std::string_view bytes) {
  check(EVP_DigestUpdate(context(ctx_), bytes.data(), bytes.size()), "EVP_DigestUpdate");
}

void Sha256::update(std::span<const unsigned char> bytes) {
  check(EVP_DigestUpdate(context(ctx_), bytes.data(), bytes.size()), "EVP_DigestUpdate");
}

std::string Sha256::hex() {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  check(EVP_DigestFinal_ex(context(ctx_), md, &len), "EVP_DigestFinal_ex");
  check(len == 32, "EVP_DigestFinal_ex (digest length)");
  static const char* digits = "0123456789abcdef";
  std::string out;
  out.reserve(len * 2);
  for (unsigned int i = 0; i < len; ++i) {
    out += digits[md[i] >> 4];
    out += digits[md[i] & 15];
  }
  return out;
}

std::string sha256_hex(std::string_view bytes) {
  Sha256 h;
  h.update(bytes);
  return h.hex();
}

void hash_double(Sha256& h, double v) {
  unsigned char b[8];
  const auto u = std::bit_cast<std::uint64_t>(v);
  for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(u >> (8 * i));
  h.update(std::span<const unsigned char>(b, 8));
}

}  // namespace stylefill
