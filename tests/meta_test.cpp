// Guards the test suite itself: ctest gets one entry per doctest case by name, and
// CMake splits names at ';' — such a case would be reported as passing without running.
#include <doctest/doctest.h>

#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "support.hpp"

using namespace stylefill;
namespace fs = std::filesystem;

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

TEST_CASE("meta: every library file includes only its own module and those below it in docs/ARCHITECTURE.md's layering") {
  // The order is docs/ARCHITECTURE.md's table (| N | `module/` | ...), so the table
  // and the code cannot drift apart.
  const std::string readme = test::slurp(fs::path(STYLEFILL_SOURCE_DIR) / "docs" / "ARCHITECTURE.md");
  std::map<std::string, int> layer;
  const std::regex row("\\n\\| (\\d+) \\| `([a-z_]+)/` \\|");
  for (std::sregex_iterator it(readme.begin(), readme.end(), row), end; it != end; ++it)
    layer[(*it)[2].str()] = std::stoi((*it)[1].str());
  REQUIRE(layer.size() >= 8);
  REQUIRE(layer.count("library"));
  const std::regex include("#include \"stylefill/([a-z_]+)/");
  int files = 0, includes = 0;
  for (const char* root : {"lib/include/stylefill", "lib/src"}) {
    const fs::path base = fs::path(STYLEFILL_SOURCE_DIR) / root;
    for (const auto& e : fs::recursive_directory_iterator(base)) {
      const std::string ext = e.path().extension().string();
      if (ext != ".hpp" && ext != ".cpp") continue;
      const std::string module = fs::relative(e.path(), base).begin()->string();
      CAPTURE(e.path().string());
      REQUIRE_MESSAGE(layer.count(module), "module '" << module << "' is not in docs/ARCHITECTURE.md's table");
      ++files;
      const std::string text = test::slurp(e.path());
      for (std::sregex_iterator it(text.begin(), text.end(), include), end; it != end; ++it) {
        const std::string dep = (*it)[1].str();
        if (dep == "generated") continue;  // the version stamp, made at build time
        ++includes;
        REQUIRE_MESSAGE(layer.count(dep), "includes unknown module '" << dep << "'");
        CHECK_MESSAGE(layer[dep] <= layer[module], module << "/ (layer " << layer[module] << ") includes " << dep
                                                          << "/ (layer " << layer[dep] << ")");
      }
    }
  }
  CHECK(files > 100);
  CHECK(includes > 300);
}

namespace {
// What a shell command prints on stdout ("(failed)" when it exits non-zero).
std::string command_output(const std::string& cmd, const fs::path& log) {
  if (std::system((cmd + " > " + log.string() + " 2>/dev/null").c_str()) != 0) return "(failed)";
  return test::slurp(log);
}
}  // namespace

TEST_CASE("meta: the binary calls no libm transcendental and has no AVX or FMA instruction (same bits on every x86-64 CPU)") {
  // glibc picks FMA or SSE2 code per CPU for these; the library's come from base/dmath.hpp.
  // An AVX or FMA instruction would mean -march crept into the build (README, Determinism).
  test::TempDir tmp("meta-cpu");
  const std::string imports = command_output("nm -D --undefined-only " + std::string(STYLEFILL_BINARY), tmp.path / "nm");
  REQUIRE(imports != "(failed)");
  const std::regex libm(R"(\b(sin|cos|tan|sincos|asin|acos|atan|atan2|sinh|cosh|tanh|exp|exp2|expm1|log|log2|log10|log1p|pow|hypot|cbrt|erf|erfc|lgamma|tgamma|cabs|carg|cexp|clog|cpow|csin|ccos)[fl]?@)");
  std::smatch m;
  CHECK_MESSAGE(!std::regex_search(imports, m, libm), "the binary imports " << m.str() << " from libm");
  CHECK(imports.find("fftw") == std::string::npos);
  const std::string code = command_output("objdump -d --no-show-raw-insn " + std::string(STYLEFILL_BINARY), tmp.path / "objdump");
  REQUIRE(code != "(failed)");
  REQUIRE(code.find("<main>:") != std::string::npos);  // a disassembly, not an empty file
  // Lines "  addr:\tmnemonic operands": a mnemonic starting with 'v' is VEX-encoded.
  std::string first_vex;
  std::istringstream lines(code);
  for (std::string line; first_vex.empty() && std::getline(lines, line);) {
    const std::size_t colon = line.find(":\t");
    if (colon == std::string::npos || line.find_first_not_of(" 0123456789abcdef") != colon) continue;
    if (line.size() > colon + 2 && line[colon + 2] == 'v') first_vex = line;
  }
  CHECK_MESSAGE(first_vex.empty(), "a VEX-encoded (AVX/FMA) instruction in the binary: " << first_vex);
}
