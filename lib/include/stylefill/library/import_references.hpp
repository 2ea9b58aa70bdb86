#pragma once
// The rotation-reference sums kept whole through an import (issue #12): the importer
// hands every clip it stores, as it parsed it, to an ImportReferences made before the
// import, and finish() writes the sums of each skeleton topology to the analysis cache.
// The first fill after an import then reads no clip for the reference; without this it
// read every captured clip twice (once for the sums, once for the DOFs).

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/library/analysis_cache.hpp"

namespace stylefill::library {

// How many of a topology's reference members (library.hpp reference_members, canonical
// order, as (id, content hash)) the cached sums cover: the row's count of first ones
// when the last one's id and the digest match them, else 0 (the sums are stale and
// recomputed from the start).
std::size_t covered_prefix(const CachedReference& cached, std::span<const std::pair<std::int64_t, std::string>> id_hash);

class ImportReferences {
 public:
  // Before any file is stored (under the corpus's writer lock): per topology already in
  // the corpus, whether its cached sums cover every reference member. Only those, and
  // topologies that the import brings in, are extended; a topology whose sums are absent
  // or stale is left to the next fill, which reads what the sums lack, as before.
  static Result<ImportReferences> begin(const corpus::Corpus& corpus);
  // One that tracks nothing (begin() failed: the import goes on, the fill sums).
  static ImportReferences none();

  // A clip the import stored (not a duplicate), with its labels and the animation it was
  // stored from. A styled clip of a topology with neutral clips changes no sums; a
  // neutral clip that sorts after the summed ones extends them; anything else (a clip
  // that sorts before them, a replaced clip) leaves its topology to the fill.
  void add(const corpus::InsertOutcome& stored, const corpus::ClipLabels& labels, const motion::Animation& animation);

  // Writes the extended sums (one transaction). Returns the clips they gained.
  Result<int> finish(corpus::Corpus& corpus);

 private:
  // Running sums over some reference members (canonical order), extended while clips
  // come after them.
  struct Sums {
    bool tracked = true;  // false: absent or stale sums, left to the fill
    motion::RotationReferenceBuilder builder;
    std::vector<std::pair<std::int64_t, std::string>> clips;  // (id, hash) summed, canonical order
    std::array<std::string, 4> last;  // the last one's (name, action, style, take)
    int added = 0;
    void add(const corpus::InsertOutcome& stored, const corpus::ClipLabels& labels, const motion::Animation& animation);
  };
  // Both candidate member sets: the neutral clips, and all clips (the members while the
  // topology has no neutral clip); finish() writes the one reference_members picks.
  struct Topology {
    int joints = -1;
    Sums neutral, all;
  };
  std::map<std::string, Topology> topologies_;
  std::string neutral_;
  bool enabled_ = true;
};

}  // namespace stylefill::library
