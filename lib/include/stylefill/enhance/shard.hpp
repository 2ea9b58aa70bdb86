#pragma once
// Sharded fills, for clusters (docs/SLURM.md): `enhance --shard K/N
// --output SHARD.db` stylizes the items of shard K of N into a shard file and never
// writes the corpus; `merge` checks a complete set of shards and writes their clips
// into the corpus in one transaction, with the ids, takes, provenance and content
// hashes of a single `enhance` run.

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/enhance/plan.hpp"

namespace stylefill::enhance {

// Shard `index` of `count` (1 <= index <= count), as in Slurm's 1-based array indices.
struct ShardSpec {
  int index = 0;
  int count = 0;
};

// Parses "K/N" with 1 <= K <= N <= 1000 (a merge keeps every shard file open); anything
// else is a usage error quoting it.
Result<ShardSpec> parse_shard_spec(std::string_view text);

// The shard (1..count) of every plan cell, by expected frames: the cells with work, the
// largest first (plan order on ties), each go to the shard with the fewest frames so far
// (the lowest index on ties), so a cell of 50 long clips and one of a short clip are not
// equal. 0 for cells with nothing to do. A pure function of the plan and `count`.
std::vector<int> assign_shards(const Plan& plan, int count);

// What a shard's clips are only valid against: every clip of the corpus (content hash,
// labels, origin), the largest clip id (the next ids follow from it) and the neutral
// style. A merge refuses shards planned on another state.
Result<std::string> corpus_state_digest(const corpus::Corpus& corpus);

// The items of a shard file, in the single run's write order: `seq` is that order.
struct ShardItem {
  int seq = 0;
  int shard = 0;  // 1..count
  std::string action, style;  // the cell
  std::int64_t input_id = 0;  // the neutral clip stylized
  std::string input_hash;
};

// SHA-256 over every item, the cells whose generated clips a --regenerate replaces and
// the stale clips a --refresh removes: shards of one plan have the same digest.
std::string plan_digest(const std::vector<ShardItem>& items,
                        const std::vector<std::pair<std::string, std::string>>& replaced_cells,
                        std::span<const std::int64_t> removed_clips = {});

}  // namespace stylefill::enhance
