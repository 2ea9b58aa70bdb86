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

TEST_CASE("meta: the binary names the commit it was built from, -dirty when the tree differs") {
  // The stamp is made at build time (scripts/stamp-version.cmake), and make test builds
  // before it tests, so the tree here is the tree that was built.
  test::TempDir tmp("meta-version");
  const auto out = [&](const std::string& cmd) {
    const fs::path log = tmp.path / "out";
    const std::string full = "cd " + std::string(STYLEFILL_SOURCE_DIR) + " && " + cmd + " > " + log.string() + " 2>/dev/null";
    if (std::system(full.c_str()) != 0) return std::string("(failed)");
    return test::slurp(log);
  };
  const std::string version = out(std::string(STYLEFILL_BINARY) + " --version");
  const std::string head = out("git rev-parse --short=12 HEAD");
  if (head == "(failed)") {
    CHECK(version.find("(unknown)") != std::string::npos);  // not a checkout
    return;
  }
  const bool dirty = !out("git --no-optional-locks status --porcelain").empty();
  const std::string commit = head.substr(0, head.find('\n')) + (dirty ? "-dirty" : "");
  CHECK_MESSAGE(version.find("(" + commit + ")") != std::string::npos, version << " vs " << commit);
}
