// Installed like a tool (README, Install): `cmake --install` into a temporary prefix,
// then the installed binary imports and fills a corpus from outside the source tree, the consumer project
// (tests/consumer) builds against the prefix with find_package and again with
// pkg-config, the man page lists every subcommand and completion completes them; the
// .deb (CPack) holds the same files under /usr and declares what the binary links.
#include <doctest/doctest.h>

#include <cstdlib>
#include <regex>

#include "cli_support.hpp"

namespace install_test {

namespace fs = std::filesystem;
using stylefill::test::shell_quote;
using stylefill::test::slurp;

// Runs a shell command line in `dir`; fails the test with its output on a non-zero exit.
std::string sh(const std::string& line, const fs::path& dir, const fs::path& log) {
  const int rc = std::system(("cd " + shell_quote(dir.string()) + " && ( " + line + " ) > " + shell_quote(log.string()) + " 2>&1").c_str());
  const std::string out = slurp(log);
  REQUIRE_MESSAGE(rc == 0, line << "\n" << out);
  return out;
}

}  // namespace install_test

using namespace install_test;

TEST_CASE("install: cmake --install gives a working binary, find_package and pkg-config consumers, the man page, completion and a .deb") {
  stylefill::test::TempDir tmp("install");
  const fs::path prefix = tmp.path / "prefix", log = tmp.path / "log";
  sh("cmake --install " + shell_quote(STYLEFILL_BUILD_DIR) + " --prefix " + shell_quote(prefix.string()), tmp.path, log);
  for (const char* f : {"bin/stylefill", "include/stylefill/corpus/coverage.hpp", "share/stylefill/schemas/corpus.sql",
                        "share/stylefill/schemas/provenance.schema.json", "share/man/man1/stylefill.1.gz",
                        "share/bash-completion/completions/stylefill"})
    CHECK_MESSAGE(fs::exists(prefix / f), f << " is not installed");
  const auto lib = [&](const std::string& rel) {
    for (const char* d : {"lib", "lib/x86_64-linux-gnu"})
      if (fs::exists(prefix / d / rel)) return prefix / d / rel;
    FAIL(rel << " is not installed");
    return fs::path();
  };
  const fs::path archive = lib("libstylefill.a"), pc_dir = lib("pkgconfig/stylefill.pc").parent_path();
  lib("cmake/stylefill/stylefillConfig.cmake");

  // The installed binary, run from a folder outside the source tree, with a corpus of its own.
  const fs::path work = tmp.path / "elsewhere";
  fs::create_directories(work);
  const std::string bin = shell_quote((prefix / "bin" / "stylefill").string());
  sh(bin + " synth bvh && " + bin + " import c.db bvh --name-template '{action}_{style}_{take}.bvh'", work, log);
  const std::string cov = sh(bin + " coverage c.db", work, log);

  // The consumer through find_package, then through pkg-config: the same cells.
  const fs::path consumer = fs::path(STYLEFILL_SOURCE_DIR) / "tests" / "consumer";
  sh("cmake -S " + shell_quote(consumer.string()) + " -B build -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=" +
         shell_quote(prefix.string()) + " && cmake --build build",
     work, log);
  const std::string by_cmake = sh("build/coverage_of c.db", work, log);
  sh("g++ -std=c++20 -O1 " + shell_quote((consumer / "coverage_of.cpp").string()) +
         " -o by_pkg $(PKG_CONFIG_PATH=" + shell_quote(pc_dir.string()) + " pkg-config --cflags --libs stylefill)",
     work, log);
  const std::string by_pkg = sh("./by_pkg c.db", work, log);
  CHECK(by_pkg == by_cmake);
  CHECK(by_cmake.find("neutral neutral") == 0);
  // The consumer lists the 3 cells stylefill's own coverage calls missing.
  int missing = 0;
  for (std::size_t at = by_cmake.find("\nmissing "); at != std::string::npos; at = by_cmake.find("\nmissing ", at + 1)) ++missing;
  CHECK(missing == 3);
  CHECK_MESSAGE(cov.find("3 missing") != std::string::npos, cov);
  // The installed binary fills them; the consumer then sees no hole.
  CHECK(sh(bin + " --help", work, log).find("enhance") != std::string::npos);
  sh(bin + " enhance c.db --quiet", work, log);
  const std::string filled = sh("build/coverage_of c.db", work, log);
  CHECK(filled.find("\nmissing ") == std::string::npos);
  CHECK(filled.find(" 1\n") != std::string::npos);  // a cell with a generated clip

  // The Python module, where the build has one: installed for Debian's python3, it opens
  // the corpus from outside the build tree.
  const bool module = fs::exists(fs::path(STYLEFILL_BUILD_DIR) / "python");
  if (module) {
    const fs::path site = prefix / "lib/python3/dist-packages";
    const std::string py = sh("cd / && PYTHONPATH=" + shell_quote(site.string()) +
                                  " /usr/bin/python3 -c 'import stylefill, sys; c = stylefill.Corpus(sys.argv[1]); "
                                  "print(stylefill.__file__, c.neutral_style, len(c.clips()))' " +
                                  shell_quote((work / "c.db").string()),
                              work, log);
    CHECK_MESSAGE(py.rfind(site.string(), 0) == 0, py);
    CHECK(py.find(" neutral 16\n") != std::string::npos);
  }

  // Every subcommand is in the man page and completes.
  const std::string man = sh("zcat " + shell_quote((prefix / "share/man/man1/stylefill.1.gz").string()), work, log);
  const std::string completion = shell_quote((prefix / "share/bash-completion/completions/stylefill").string());
  for (const char* sub : {"import", "coverage", "plan", "enhance", "merge", "export", "eval", "report", "verify"}) {
    CHECK_MESSAGE(man.find(std::string(".SS ") + sub) != std::string::npos, sub << " is not in stylefill(1)");
    const std::string word = std::string(sub).substr(0, 3);
    const std::string got = sh("bash -c " + shell_quote("source " + completion + "; COMP_WORDS=(" + bin + " " + word +
                                                        "); COMP_CWORD=1; _stylefill; echo \"${COMPREPLY[*]}\""),
                               work, log);
    CHECK_MESSAGE(got.find(sub) != std::string::npos, word << " completes to " << got);
  }
  const std::string opts = sh("bash -c " + shell_quote("source " + completion + "; COMP_WORDS=(" + bin +
                                                       " enhance --thr); COMP_CWORD=2; _stylefill; echo \"${COMPREPLY[*]}\""),
                              work, log);
  CHECK(opts == "--threads\n");

  // The .deb: the same files under /usr, Depends from the binary's libraries, and the
  // binary it carries runs.
  const fs::path pkg = tmp.path / "pkg";
  sh("cpack -G DEB -B " + shell_quote(pkg.string()) + " --config " + shell_quote(std::string(STYLEFILL_BUILD_DIR) + "/CPackConfig.cmake"),
     tmp.path, log);
  fs::path deb;
  for (const auto& e : fs::directory_iterator(pkg))
    if (e.path().extension() == ".deb") deb = e.path();
  REQUIRE_MESSAGE(!deb.empty(), "cpack wrote no .deb");
  CHECK(std::regex_match(deb.filename().string(), std::regex(R"(stylefill_\d+\.\d+\.\d+_amd64\.deb)")));
  const std::string contents = sh("dpkg-deb -c " + shell_quote(deb.string()), tmp.path, log);
  for (const char* f : {"./usr/bin/stylefill", "./usr/share/man/man1/stylefill.1.gz", "./usr/share/stylefill/schemas/corpus.sql",
                        "libstylefill.a", "stylefillConfig.cmake", "stylefill.pc", "./usr/include/stylefill/corpus/corpus.hpp"})
    CHECK_MESSAGE(contents.find(f) != std::string::npos, f << " is not in the .deb");
  if (module) {
    CHECK(contents.find("./usr/lib/python3/dist-packages/stylefill.cpython-311-x86_64-linux-gnu.so") != std::string::npos);
    CHECK(sh("dpkg-deb -f " + shell_quote(deb.string()) + " Recommends", tmp.path, log).find("python3-numpy") != std::string::npos);
  }
  const std::string depends = sh("dpkg-deb -f " + shell_quote(deb.string()) + " Depends", tmp.path, log);
  for (const char* d : {"libsleef3", "libsqlite3-0", "libssl3", "libgomp1", "libc6"})
    CHECK_MESSAGE(depends.find(d) != std::string::npos, "Depends lacks " << d << ": " << depends);
  sh("dpkg-deb -x " + shell_quote(deb.string()) + " root && root/usr/bin/stylefill --version", tmp.path, log);
}
