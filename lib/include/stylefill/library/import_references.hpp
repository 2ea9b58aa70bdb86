#pragma once
// The rotation-reference sums kept whole through an import (issue #12): the importer
// hands every clip it stores, as it parsed it, to an ImportReferences made before the
// import, and finish() writes the sums of each skeleton topology to the analysis cache.
// The first fill after an import then reads no clip for the reference; without this it
// read every captured clip twice (once for the sums, once for the DOFs).

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/library/analysis_cache.hpp"

namespace stylefill::library {

// How many of a topology's captured clips (id order, as (id, content hash)) the cached
// sums cover: all `cached.clips` first ones when the row's count, last id and digest
// match them, else 0 (the sums are stale and recomputed from the start).
std::size_t covered_prefix(const CachedReference& cached, std::span<const std::pair<std::int64_t, std::string>> id_hash);

class ImportReferences {
 public:
  // Before any file is stored (under the corpus's writer lock): per topology already in
  // the corpus, whether its cached sums cover every captured clip. Only those, and
  // topologies that the import brings in, are extended; a topology whose sums are absent
  // or stale is left to the next fill, which reads what the sums lack, as before.
  static Result<ImportReferences> begin(const corpus::Corpus& corpus);
  // One that tracks nothing (begin() failed: the import goes on, the fill sums).
  static ImportReferences none();

  // A clip the import stored (not a duplicate), with the animation it was stored from.
  // Clips must come in id order, as the importer stores them; one that does not leaves
  // its topology to the fill.
  void add(const corpus::InsertOutcome& stored, const motion::Animation& animation);

  // Writes the extended sums (one transaction). Returns the clips they gained.
  Result<int> finish(corpus::Corpus& corpus);

 private:
  struct Topology {
    bool tracked = true;  // false: absent or stale sums, left to the fill
    int joints = -1;
    motion::RotationReferenceBuilder builder;
    std::vector<std::pair<std::int64_t, std::string>> clips;  // (id, hash), id order
    int added = 0;
  };
  std::map<std::string, Topology> topologies_;
  bool enabled_ = true;
};

}  // namespace stylefill::library
