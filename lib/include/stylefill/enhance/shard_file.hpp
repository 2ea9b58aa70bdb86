#pragma once
// Shard files (schemas/shard.sql): the writer that `enhance --shard` fills and renames
// into place when complete, and the reader `merge` checks (fuzzed: tests/fuzz/fuzz_shard.cpp).

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "stylefill/corpus/sqlite.hpp"
#include "stylefill/enhance/shard.hpp"

namespace stylefill::enhance {

inline constexpr std::string_view kShardFormat = "stylefill-shard";
inline constexpr int kShardVersion = 2;  // 2: the header's removed_clips

struct ShardHeader {
  std::string tool_version, git_commit, settings_hash, corpus_state, plan_digest;
  int index = 0, count = 0;
  nlohmann::json job_config;
  std::vector<std::pair<std::string, std::string>> replaced_cells;
  std::vector<std::int64_t> removed_clips;  // --refresh: stale clips the merge deletes
};

// One generated clip as a shard stores it.
struct ShardClip {
  int seq = 0;
  std::string name, action, style, take;
  double frame_time = 0;
  int frame_count = 0, channel_count = 0;
  std::vector<unsigned char> frames;
  std::string hash, provenance;
};

// Writes a shard into `path + ".stylefill-tmp-HOST-PID"` and renames it to `path` on commit()
// (after an fsync of the file and then of the folder), so `path` is only ever a complete
// shard. An existing `path` is replaced only if it is a shard file. Destroyed without
// commit(), the temporary file is removed.
class ShardWriter {
 public:
  static Result<std::unique_ptr<ShardWriter>> create(const std::string& path, const ShardHeader& header,
                                                     const std::vector<ShardItem>& items);
  ~ShardWriter();
  Status add(const ShardClip& clip);
  Status commit();
  const std::string& path() const { return path_; }

 private:
  ShardWriter(std::string path, std::string tmp, corpus::sql::Database db)
      : path_(std::move(path)), tmp_(std::move(tmp)), db_(std::move(db)) {}
  std::string path_, tmp_;
  std::optional<corpus::sql::Database> db_;
  bool committed_ = false;
};

// A shard file opened read-only: its header and items, checked for form (tables exactly
// as schemas/shard.sql makes them, format, version, keys, whole numbers in range, items
// numbered 0..n-1 of shards 1..count, the plan digest of its items), and its clips on
// demand.
class ShardReader {
 public:
  static Result<ShardReader> open(const std::string& path);
  const ShardHeader& header() const { return header_; }
  const std::vector<ShardItem>& items() const { return items_; }
  const std::string& path() const { return db_.path(); }
  // The seqs of the clips it holds, ascending.
  Result<std::vector<int>> clip_seqs() const;
  Result<ShardClip> clip(int seq) const;

 private:
  ShardReader(corpus::sql::Database db) : db_(std::move(db)) {}
  corpus::sql::Database db_;
  ShardHeader header_;
  std::vector<ShardItem> items_;
};

}  // namespace stylefill::enhance
