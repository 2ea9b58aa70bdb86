#pragma once
// `stylefill merge DB SHARD.db...`: the second half of a sharded fill (shard.hpp).
// Every check comes first and names the shard and the reason; then everything is
// written in one transaction (the job record, the --regenerate deletes, the clips in
// the single run's order), so a refused or failed merge leaves the corpus unchanged.

#include <span>
#include <string>

#include "stylefill/corpus/corpus.hpp"

namespace stylefill::enhance {

struct MergeReport {
  bool already_merged = false;  // a job recorded merging this set (its plan and corpus state): nothing done
  int shards = 0;
  int clips_written = 0, clips_replaced = 0;
  long long frames_written = 0;
  std::int64_t job_id = 0;
  double seconds = 0;
};

// Merges into `corpus` (opened read_write; takes the corpus lock). Refuses, writing
// nothing: a file that is not a shard; shards of another build (version and commit),
// settings or plan than each other; a build other than this one; a missing or
// duplicated shard index; a shard without one of its items or with another's; a clip
// whose frames do not match its content hash or whose labels or provenance do not match
// its item (labels, name, take, input clip, settings); a corpus that changed since the
// shards were planned. Merging the same set again is a no-op (already_merged), found by
// the job record of the first merge; a set with no work writes no job (job_id 0).
Result<MergeReport> merge_shards(corpus::Corpus& corpus, std::span<const std::string> shard_paths);

}  // namespace stylefill::enhance
