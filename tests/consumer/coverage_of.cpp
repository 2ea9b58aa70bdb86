// Prints a corpus's coverage through stylefill's public API: one "action style
// captured generated" line per cell, then "missing action style" per hole.
#include <cstdio>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/corpus/coverage.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: coverage_of DB\n");
    return 2;
  }
  using namespace stylefill::corpus;
  auto corpus = Corpus::open(argv[1], OpenMode::read_only);
  if (!corpus.ok()) {
    std::fprintf(stderr, "%s\n", corpus.error().to_string().c_str());
    return 1;
  }
  auto cov = coverage(*corpus);
  if (!cov.ok()) {
    std::fprintf(stderr, "%s\n", cov.error().to_string().c_str());
    return 1;
  }
  std::printf("neutral %s\n", cov->neutral.c_str());
  for (const CoverageCell& c : cov->cells) std::printf("%s %s %d %d\n", c.action.c_str(), c.style.c_str(), c.captured, c.generated);
  for (const MissingCell& m : cov->missing) std::printf("missing %s %s\n", m.action.c_str(), m.style.c_str());
  return 0;
}
