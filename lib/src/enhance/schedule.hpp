#pragma once
// The fill's work (private to enhance/): every (cell, neutral input) pair of the plan not
// yet written, grouped by (style, skeleton), since a group shares one style database,
// and numbered in plan order. That number (`seq`) is the order clips are written in, by
// a run or by the merge of its shards, so ids never depend on threads or shards.

#include <string>
#include <vector>

#include "stylefill/enhance/plan.hpp"
#include "stylefill/enhance/shard.hpp"
#include "stylefill/transfer/style_db.hpp"

namespace stylefill::enhance {

struct WorkItem {
  int cell = -1;   // index into Plan::cells
  int input = -1;  // index into that cell's inputs
  const transfer::LibraryClip* target = nullptr;
  int seq = 0;  // position in the write order of the whole plan (every shard)
};

struct WorkGroup {
  std::string style, skeleton;  // skeleton: the topology key
  std::vector<WorkItem> items;
};

struct WorkSchedule {
  std::vector<WorkGroup> groups;     // in plan order: one style's groups are consecutive
  std::vector<ShardItem> all_items;  // every item of the plan, by seq, with its shard
};

// The schedule of `plan`'s fillable cells over `library` (the staged library's clips).
// `shard_of`, when not empty, gives each cell's shard (assign_shards).
WorkSchedule schedule_work(const Plan& plan, const std::vector<transfer::LibraryClip>& library,
                           const std::vector<int>& shard_of);

// Drops every item of another shard than `index`, and the groups left empty.
void keep_shard(WorkSchedule& schedule, const std::vector<int>& shard_of, int index);

}  // namespace stylefill::enhance
