#pragma once
// Kill points for the crash tests (tests/enhance_test.cpp, tests/concurrency_test.cpp,
// tests/corpus_import_test.cpp), read from the environment by the shipped binary:
//   STYLEFILL_TEST_HOOK=KIND:N  with KIND one the command accepts (see its source).
// Read only when STYLEFILL_TEST_MODE=1 is set too, so a stray variable cannot kill a
// real run. Unset, unconfirmed, of another kind or malformed, it does nothing.

#include <initializer_list>
#include <optional>
#include <string>

namespace stylefill::cli {

struct TestHookSpec {
  std::string kind;  // e.g. "kill-after-clip"
  long long count = 0;  // N >= 0
};

// The hook from the environment when it is confirmed and its kind is one of `kinds`.
std::optional<TestHookSpec> test_hook_from_env(std::initializer_list<const char*> kinds);

}  // namespace stylefill::cli
