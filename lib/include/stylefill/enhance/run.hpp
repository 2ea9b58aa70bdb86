#pragma once
// The enhancement job: fill every planned cell and write the clips back. Work items
// are (cell, neutral clip) pairs. Per style (and skeleton) the StyleDb is built once
// and shared read-only; items are stylized in parallel (OpenMP) in rounds and written
// in plan order, one transaction per round, so ids, frames and hashes do not depend on
// the thread count or the round size, and a crash leaves only whole clips (a rerun resumes).

#include <atomic>
#include <functional>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/enhance/plan.hpp"
#include "stylefill/enhance/shard.hpp"
#include "stylefill/library/analysis_cache.hpp"

namespace stylefill::enhance {

struct Progress {
  int cells_done = 0, cells_total = 0;
  long long frames_done = 0, frames_total = 0;
  double seconds = 0;
};

struct EnhanceOptions {
  PlanFilter filter;
  transfer::TransferSettings settings;
  int threads = 0;  // 0: OpenMP's default (OMP_NUM_THREADS or the core count)
  bool dry_run = false;  // plan, build nothing, write nothing
  const std::atomic<bool>* interrupt = nullptr;  // set by a signal handler; checked between clips
  std::function<void(const Progress&)> progress;  // called from the writing thread
  std::string job_config_extra;  // JSON text of anything else worth recording (e.g. config file path)
  // Clips stylized, then written in one commit, per round: a round's results (animation
  // and encoded frames, about 1 MB per Bandai clip) are held at once, and a crash loses
  // at most the round being committed. Any value gives the same bytes.
  int batch_clips = 32;
  // The persistent analysis cache (library/analysis_cache.hpp): a fill that writes the
  // corpus reads and updates it; a dry run or a shard only reads it; `false` neither
  // reads nor writes it. The bytes written are the same either way.
  bool analysis_cache = true;
  // Run only shard K of N (shard.hpp): the corpus is only read (it may be opened
  // read_only), no lock is taken, and the clips go to the shard file `shard_output`
  // (required unless dry_run), which appears only when complete.
  std::optional<ShardSpec> shard;
  std::string shard_output;
  // Recompute one generated clip instead of filling (enhance/explain.hpp; with dry_run
  // and a filter of its cell): the clip `explain_clip` made from the neutral clip
  // `explain_target` is stylized again, nothing is written, and the complete list of
  // the clips it used goes to EnhanceReport::explained. A stale clip is refused.
  std::int64_t explain_clip = 0, explain_target = 0;
};

// What explain_clip recomputed: the clip's content hash, every database clip with a
// share (`used` entries, provenance.hpp's use_json), the ones provenance lists
// (listed_uses) and their summary (uses_summary).
struct Recomputed {
  std::string content_hash;
  nlohmann::json used, listed, uses;
};

struct EnhanceReport {
  std::int64_t job_id = 0;  // 0 for a dry run or when there was nothing to do
  int cells_planned = 0, cells_unfillable = 0, cells_filled = 0;
  int clips_written = 0, clips_resumed = 0, clips_replaced = 0;
  // --refresh: stale clips replaced by a new clip of their take, and stale clips deleted
  // because no input makes them any more.
  int clips_refreshed = 0, clips_removed = 0;
  long long frames_written = 0;
  double seconds = 0;
  // Where the wall time went (seconds): loading and decomposing the library, planning,
  // building style databases, stylizing (parallel), writing to SQLite.
  double t_library = 0, t_plan = 0, t_style_db = 0, t_stylize = 0, t_write = 0;
  bool interrupted = false;
  library::CacheCounts cache;  // what the analysis cache gave (all zero when off)
  Plan plan;
  std::vector<ShardItem> shard_items;  // with `shard`: this shard's items (also for a dry run)
  std::string shard_path;              // the shard file written, or ""
  std::optional<Recomputed> explained;  // with explain_clip
};

// Runs the job on `corpus` (opened read_write; read_only for a shard or a dry run).
// Takes the corpus lock (lock.hpp) unless it only reads.
// An interrupt stops between clips: the job is marked interrupted and the report
// says so (the caller exits 130); what was written stays whole.
Result<EnhanceReport> run_enhance(corpus::Corpus& corpus, const EnhanceOptions& options);

}  // namespace stylefill::enhance
