#pragma once
// What the benchmarks share: a corpus opened read-only with its library, and the
// neutral clips of the actions that have no other style (Bandai-1's 84 missing cells).

#include <cstdio>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "stylefill/library/library.hpp"

namespace stylefill::bench {

struct BenchCorpus {
  std::unique_ptr<corpus::Corpus> corpus;
  std::string neutral;
  std::vector<transfer::LibraryClip> library;
  // Ids of the neutral clips of actions with no other style, in id order.
  std::vector<std::int64_t> neutral_only;
};

// Opens `path` and loads its library; prints the error and gives nullopt on failure.
inline std::optional<BenchCorpus> open_bench_corpus(const char* path) {
  auto c = corpus::Corpus::open(path, corpus::OpenMode::read_only);
  if (!c.ok()) {
    std::fprintf(stderr, "%s\n", c.error().to_string().c_str());
    return std::nullopt;
  }
  BenchCorpus b;
  b.corpus = std::make_unique<corpus::Corpus>(std::move(c).value());
  auto neutral = library::neutral_style_of(*b.corpus);
  auto lib = library::load_library(*b.corpus, {}, library::CacheMode::off);  // the benchmark times the decomposition
  if (!neutral.ok() || !lib.ok()) {
    std::fprintf(stderr, "%s: cannot load the library\n", path);
    return std::nullopt;
  }
  b.neutral = *neutral;
  b.library = std::move(lib).value();
  std::set<std::string> styled;
  for (const auto& clip : b.library)
    if (clip.style != b.neutral) styled.insert(clip.action);
  for (const auto& clip : b.library)
    if (clip.style == b.neutral && !styled.count(clip.action)) b.neutral_only.push_back(clip.id);
  return b;
}

}  // namespace stylefill::bench
