#include "test_hook.hpp"

#include <cstdlib>
#include <string_view>

namespace stylefill::cli {

std::optional<TestHookSpec> test_hook_from_env(std::initializer_list<const char*> kinds) {
  const char* mode = std::getenv("STYLEFILL_TEST_MODE");
  if (!mode || std::string_view(mode) != "1") return std::nullopt;
  const char* env = std::getenv("STYLEFILL_TEST_HOOK");
  if (!env) return std::nullopt;
  const std::string s(env);
  for (const char* kind : kinds) {
    const std::string prefix = std::string(kind) + ":";
    if (s.rfind(prefix, 0) != 0 || s.size() == prefix.size()) continue;
    char* end = nullptr;
    const long long n = std::strtoll(s.c_str() + prefix.size(), &end, 10);
    if (*end != '\0' || n < 0) return std::nullopt;
    return TestHookSpec{kind, n};
  }
  return std::nullopt;
}

}  // namespace stylefill::cli
