#pragma once
// Property checks for the fuzz targets. Unlike assert() they stay on in Release
// builds (the ctest replay is built with NDEBUG): a violated property prints what
// failed and aborts, which libFuzzer reports as a crash and ctest as a failure.

#include <cstdio>
#include <cstdlib>
#include <string>

namespace stylefill::fuzz {

[[noreturn]] inline void property_failed(const char* what, const std::string& detail, const char* file, int line) {
  std::fprintf(stderr, "%s:%d: fuzz property violated: %s\n", file, line, what);
  if (!detail.empty()) std::fprintf(stderr, "  %s\n", detail.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace stylefill::fuzz

// Aborts when `cond` is false; `detail` (a std::string expression) is printed too.
#define FUZZ_CHECK_MSG(cond, detail) \
  do {                               \
    if (!(cond)) ::stylefill::fuzz::property_failed(#cond, (detail), __FILE__, __LINE__); \
  } while (0)
#define FUZZ_CHECK(cond) FUZZ_CHECK_MSG(cond, std::string())
