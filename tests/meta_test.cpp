// Guards the test suite itself: ctest gets one entry per doctest case by name, and
// CMake splits names at ';' — such a case would be reported as passing without running.
#include <doctest/doctest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "support.hpp"

TEST_CASE("meta: no test case name contains a semicolon (ctest would run nothing for it)") {
  int cases = 0;
  const std::regex test_case("TEST_CASE\\(\"([^\"]*)\"");
  for (const auto& e : stylefill::test::fs::directory_iterator(stylefill::test::fs::path(STYLEFILL_SOURCE_DIR) / "tests")) {
    if (e.path().extension() != ".cpp") continue;
    std::ifstream in(e.path());
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    for (std::sregex_iterator it(text.begin(), text.end(), test_case), end; it != end; ++it) {
      ++cases;
      CHECK_MESSAGE((*it)[1].str().find(';') == std::string::npos, e.path().filename().string() << ": " << (*it)[1].str());
    }
  }
  CHECK(cases > 50);
}
