#include "stylefill/enhance/run.hpp"

#include <omp.h>
#include <sqlite3.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <optional>

#include "stylefill/corpus/encoding.hpp"
#include "stylefill/corpus/export.hpp"
#include "stylefill/enhance/library.hpp"
#include "stylefill/corpus/lock.hpp"
#include "stylefill/enhance/provenance.hpp"
#include "stylefill/enhance/synthesize.hpp"
#include "stylefill/generated/version.hpp"
#include "stylefill/transfer/settings_json.hpp"
#include "jobs.hpp"
#include "round_writer.hpp"
#include "shard_file.hpp"
#include "stylefill/base/sha256.hpp"

namespace stylefill::enhance {

namespace {

using Clock = std::chrono::steady_clock;


struct Item {
  int cell = -1;
  int input = -1;
  const transfer::LibraryClip* target = nullptr;
  int seq = 0;  // position in the write order of the whole plan (every shard)
};

// The shard file's header for this run.
ShardHeader shard_header(const EnhanceOptions& o, const std::string& state, const std::string& plan_hash,
                         const std::vector<std::pair<std::string, std::string>>& replaced) {
  ShardHeader h;
  h.tool_version = kVersion;
  h.git_commit = kGitCommit;
  h.settings_hash = sha256_hex(transfer::to_json(o.settings).dump());
  h.corpus_state = state;
  h.plan_digest = plan_hash;
  h.index = o.shard->index;
  h.count = o.shard->count;
  h.job_config = job_config(o);
  h.job_config.erase("threads");  // a shard's thread count is its node's business
  h.replaced_cells = replaced;
  return h;
}

}  // namespace

Result<EnhanceReport> run_enhance(corpus::Corpus& corpus, const EnhanceOptions& o) {
  const auto t0 = Clock::now();
  // A shard writes its own file, never the corpus (which may be read-only).
  const bool sharded = o.shard.has_value();
  if (sharded && (o.shard->index < 1 || o.shard->index > o.shard->count))
    return make_error(ErrorCode::usage, "shard index out of range");
  if (sharded && !o.dry_run && o.shard_output.empty())
    return make_error(ErrorCode::usage, "a shard needs an output file (--output SHARD.db)");
  // A dry run writes nothing, so it takes no writer lock (like plan) and runs beside a writer.
  std::optional<corpus::WriterLock> lock;
  if (!o.dry_run && !sharded) {
    SF_ASSIGN(corpus::WriterLock held, corpus::WriterLock::acquire(corpus.path(), "enhance"));
    lock.emplace(std::move(held));
    SF_TRY(close_stale_jobs(corpus));
  }
  auto lap = [t = Clock::now()]() mutable {
    const auto now = Clock::now();
    const double s = std::chrono::duration<double>(now - t).count();
    t = now;
    return s;
  };
  // One snapshot for the whole of a shard's run (it never writes the corpus): a writer
  // committing meanwhile cannot make its plan, state digest and clips disagree.
  std::optional<corpus::sql::ReadTransaction> snapshot;
  if (sharded) {
    SF_ASSIGN(corpus::sql::ReadTransaction tx, corpus::sql::ReadTransaction::begin(corpus.database()));
    snapshot.emplace(std::move(tx));
  }
  // The library in stages: references and neutral clips now, each style's clips when
  // its group runs (memory follows the work, not the corpus).
  SF_ASSIGN(const std::string neutral, neutral_style_of(corpus));
  SF_ASSIGN(std::unique_ptr<StagedLibrary> staged, StagedLibrary::open(corpus, o.settings.motion, neutral));
  const std::vector<transfer::LibraryClip>& library = staged->clips();
  EnhanceReport report;
  report.t_library = lap();
  SF_ASSIGN(report.plan, make_plan(corpus, library, o.filter, o.settings));
  report.t_plan = lap();
  const Plan& plan = report.plan;
  for (const auto& c : plan.cells) (c.unfillable.empty() ? report.cells_planned : report.cells_unfillable) += 1;

  // Work per style and skeleton, in plan order; `seq` numbers the items of the whole
  // plan in that order, which is the order they are written in (by this run or a merge).
  std::map<std::int64_t, const transfer::LibraryClip*> by_id;
  for (const auto& c : library) by_id[c.id] = &c;
  std::map<std::pair<std::string, std::string>, std::vector<Item>> groups;
  std::vector<std::pair<std::string, std::string>> group_order;
  for (std::size_t ci = 0; ci < plan.cells.size(); ++ci) {
    const PlanCell& c = plan.cells[ci];
    if (!c.unfillable.empty()) continue;
    for (std::size_t ii = 0; ii < c.inputs.size(); ++ii) {
      if (c.inputs[ii].done) continue;
      const transfer::LibraryClip* t = by_id.at(c.inputs[ii].id);
      const auto key = std::make_pair(c.style, t->skeleton);
      if (!groups.count(key)) group_order.push_back(key);
      groups[key].push_back({static_cast<int>(ci), static_cast<int>(ii), t});
    }
  }
  std::vector<ShardItem> all_items;
  const std::vector<int> shard_of = sharded ? assign_shards(plan, o.shard->count) : std::vector<int>();
  for (const auto& key : group_order)
    for (Item& it : groups[key]) {
      it.seq = static_cast<int>(all_items.size());
      const PlanCell& c = plan.cells[it.cell];
      all_items.push_back({it.seq, sharded ? shard_of[it.cell] : 0, c.action, c.style, c.inputs[it.input].id,
                           c.inputs[it.input].hash});
    }
  std::unique_ptr<ShardWriter> shard_file;
  if (sharded) {
    for (const ShardItem& it : all_items)
      if (it.shard == o.shard->index) report.shard_items.push_back(it);
    // Only this shard's cells remain (groups of no item go).
    std::vector<std::pair<std::string, std::string>> kept;
    for (const auto& key : group_order) {
      auto& items = groups[key];
      std::erase_if(items, [&](const Item& it) { return shard_of[it.cell] != o.shard->index; });
      if (!items.empty()) kept.push_back(key);
    }
    group_order = std::move(kept);
    if (!o.dry_run) {
      SF_ASSIGN(const std::string state, corpus_state_digest(corpus));
      const auto replaced = replaced_cells(plan);
      SF_ASSIGN(shard_file, ShardWriter::create(o.shard_output, shard_header(o, state, plan_digest(all_items, replaced), replaced),
                                                all_items));
      report.shard_path = o.shard_output;
    }
  }
  if (o.dry_run) return report;
  if (report.cells_planned == 0 || group_order.empty()) {
    if (shard_file) SF_TRY(shard_file->commit());  // an empty shard still counts towards the set
    return report;
  }

  // The worker count goes to the parallel regions as num_threads: a library does not
  // change the process's OpenMP default (cmd/ may).
  const int threads = o.threads > 0 ? o.threads : omp_get_max_threads();
  if (!sharded) {
    SF_ASSIGN(report.job_id, start_job(corpus, job_config(o)));
  }
  // The writer thread (made just before the loop, so that it is joined before the state
  // its rounds read goes); fail() waits for it first.
  RoundWriter* writer_of_run = nullptr;
  auto fail = [&](Error e) -> Error {
    if (writer_of_run) (void)writer_of_run->finish();  // its first error is `e` or came back from push()
    report.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    if (!sharded) (void)finish_job(corpus, report.job_id, "failed", report);
    return e;
  };
  if (o.filter.regenerate && !sharded) {
    // One transaction for the deletes, ended (committed or rolled back) before fail()
    // records the job as failed.
    auto replaced = [&]() -> Result<int> {
      SF_ASSIGN(corpus::sql::Transaction tx, corpus::sql::Transaction::begin(corpus.database()));
      SF_ASSIGN(const int n, delete_generated(corpus, replaced_cells(plan)));
      SF_TRY(tx.commit());
      return n;
    }();
    if (!replaced.ok()) return fail(replaced.take_error());
    report.clips_replaced = *replaced;
  }
  std::vector<corpus::ClipRecord> captured;
  {
    corpus::ClipFilter f;
    f.origin = corpus::Origin::captured;
    auto c = corpus.list_clips(f);
    if (!c.ok()) return fail(c.take_error());
    captured = std::move(c).value();
  }
  const std::string digest = corpus::corpus_digest(captured);

  Progress progress;
  std::vector<int> remaining(plan.cells.size(), 0);
  for (const auto& key : group_order)
    for (const Item& it : groups[key]) ++remaining[it.cell];
  for (std::size_t ci = 0; ci < plan.cells.size(); ++ci) {
    const auto& c = plan.cells[ci];
    if (!c.unfillable.empty() || (sharded && shard_of[ci] != o.shard->index)) continue;
    ++progress.cells_total;
    progress.frames_total += c.expected_frames;
    for (const auto& in : c.inputs) report.clips_resumed += in.done ? 1 : 0;
    if (remaining[ci] == 0) ++progress.cells_done;
  }

  // Each neutral clip is stylized once per style: its DOFs (the library's), world
  // positions, contacts and skate are prepared once, on first use, and reused.
  std::map<std::int64_t, transfer::PreparedTarget> prepared;
  // One set of FFT plans for every style group: each clip length is planned once.
  const auto plans = std::make_shared<spectral::FftPlans>();
  // Rounds are written on this thread, beside the stylizing of the next round.
  RoundWriter writer;
  writer_of_run = &writer;
  std::string loaded_style;
  for (const auto& key : group_order) {
    const std::vector<Item>& items = groups[key];
    lap();
    if (key.first != loaded_style) {  // groups of one style are consecutive (plan order)
      if (!loaded_style.empty()) staged->release(loaded_style);
      if (Status st = staged->load(key.first); !st.ok()) return fail(st.take_error());
      loaded_style = key.first;
      report.t_library += lap();
    }
    std::vector<transfer::LibraryClip> clips;
    for (const auto& c : library)
      if (c.skeleton == key.second && (c.style == plan.neutral || c.style == key.first)) clips.push_back(c);
    std::vector<int> lengths;
    for (const Item& it : items) lengths.push_back(it.target->motion->frame_count);
    auto synth = StyleSynthesizer::build(std::move(clips), plan.neutral, key.first, o.settings, lengths, threads, plans);
    if (!synth.ok()) return fail(synth.take_error());
    const StyleSynthesizer& synthesizer = **synth;
    report.t_style_db += lap();

    // The group in rounds of batch_clips clips (bounds the results held at once); results
    // are written in plan order.
    if (o.interrupt && o.interrupt->load()) break;
    const std::size_t kBatch = static_cast<std::size_t>(std::max(1, o.batch_clips));
    for (std::size_t b0 = 0; b0 < items.size(); b0 += kBatch) {
      if (o.interrupt && o.interrupt->load()) break;
      const std::span<const Item> batch(items.data() + b0, std::min(kBatch, items.size() - b0));
      const std::size_t n = batch.size();
      std::vector<const transfer::LibraryClip*> fresh;
      std::vector<std::shared_ptr<const motion::Animation>> loaded;
      for (std::size_t i = 0; i < n; ++i) {
        const transfer::LibraryClip* t = batch[i].target;
        if (prepared.count(t->id) || std::find(fresh.begin(), fresh.end(), t) != fresh.end()) continue;
        auto a = corpus.load_animation(t->id);  // SQLite: on this thread
        if (!a.ok()) return fail(a.take_error());
        fresh.push_back(t);
        loaded.push_back(std::make_shared<const motion::Animation>(std::move(a).value()));
      }
      std::vector<std::optional<Result<transfer::PreparedTarget>>> made(fresh.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
      for (int k = 0; k < static_cast<int>(fresh.size()); ++k)
        made[k] = transfer::prepare_target(loaded[k], o.settings, fresh[k]->motion->reference, fresh[k]->motion);
      for (std::size_t k = 0; k < fresh.size(); ++k) {
        if (!made[k]->ok()) return fail(made[k]->take_error());
        prepared.emplace(fresh[k]->id, std::move(**made[k]));
      }
      std::vector<const transfer::PreparedTarget*> targets;
      for (std::size_t i = 0; i < n; ++i) targets.push_back(&prepared.at(batch[i].target->id));
      // Encoded and hashed by the workers, so the writer only talks to SQLite. What the
      // round reads lives in `round` (or outlives the writer): the synthesizer goes with
      // its group, so the round keeps its database.
      struct Round {
        std::vector<Item> items;
        std::vector<std::string> content_hashes;
        std::vector<std::vector<unsigned char>> blobs;
        std::vector<Result<transfer::ClipResult>> results;
        std::shared_ptr<const transfer::StyleDb> db;
      };
      auto round = std::make_shared<Round>();
      round->items.assign(batch.begin(), batch.end());
      round->content_hashes.resize(n);
      round->blobs.resize(n);
      round->db = synthesizer.db_ptr();
      round->results = synthesizer.run(targets, [&](int i, const transfer::ClipResult& r) {
        const motion::Animation& a = r.animation;
        round->blobs[i] = corpus::encode_frames(a);
        round->content_hashes[i] = corpus::content_hash(corpus::skeleton_hash(*a.skeleton), a.frame_time, a.frame_count,
                                                        a.skeleton->channel_count(), round->blobs[i]);
      });
      report.t_stylize += lap();

      Status queued = writer.push([&, round]() -> Status {
        const auto w0 = Clock::now();
        for (std::size_t i = 0; i < round->items.size(); ++i) {
          if (o.interrupt && o.interrupt->load()) break;
          auto& res = round->results[i];
          const Item& it = round->items[i];
          const PlanCell& cell = plan.cells[it.cell];
          const PlannedInput& in = cell.inputs[it.input];
          if (!res.ok()) {
            Error e = res.take_error();
            e.message = "stylizing clip " + std::to_string(in.id) + " (" + in.name + ") as '" + cell.style + "': " + e.message;
            return e;
          }
          const transfer::ClipResult& r = *res;
          ProvenanceInput pin;
          pin.name = generated_name(in.name, cell.style);
          pin.action = cell.action;
          pin.style = cell.style;
          pin.take = generated_take(in.take);
          pin.content_hash = round->content_hashes[i];
          pin.frames = r.animation.frame_count;
          pin.fps = r.animation.fps();
          pin.target = it.target;
          pin.db = round->db.get();
          pin.result = &r;
          pin.settings = &o.settings;
          pin.corpus_digest = digest;
          pin.captured_clips = static_cast<int>(captured.size());
          pin.job_id = report.job_id;
          pin.created_at = utc_now();
          if (shard_file) {
            ShardClip sc;
            sc.seq = it.seq;
            sc.name = pin.name;
            sc.action = pin.action;
            sc.style = pin.style;
            sc.take = pin.take;
            sc.frame_time = r.animation.frame_time;
            sc.frame_count = r.animation.frame_count;
            sc.channel_count = r.animation.skeleton->channel_count();
            sc.frames = std::move(round->blobs[i]);
            sc.hash = round->content_hashes[i];
            sc.provenance = provenance_document(pin).dump();
            SF_TRY(shard_file->add(sc));
          } else {
          corpus::NewClip nc;
          nc.animation = &r.animation;
          nc.labels = {pin.name, pin.action, pin.style, pin.take};
          nc.origin = corpus::Origin::generated;
          nc.provenance = provenance_document(pin);
          nc.job_id = report.job_id;
          nc.frames_blob = &round->blobs[i];
          nc.content_hash = round->content_hashes[i];
          SF_ASSIGN(const corpus::InsertOutcome out, corpus.insert_clip(nc));
          if (out.duplicate)
            return make_error(ErrorCode::conflict,
                              "the clip generated for " + cell.action + "/" + cell.style + " from '" + in.name +
                                  "' has the same content as " + out.describe() + "; nothing was written for it",
                              corpus.path());
          }
          ++report.clips_written;
          report.frames_written += r.animation.frame_count;
          progress.frames_done += r.animation.frame_count;
          if (--remaining[it.cell] == 0) {
            ++progress.cells_done;
            ++report.cells_filled;
          }
          progress.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
          if (o.progress) o.progress(progress);
        }
        round->results.clear();  // the round's clips are written: free them now
        round->blobs.clear();
        report.t_write += std::chrono::duration<double>(Clock::now() - w0).count();
        return {};
      });
      if (!queued.ok()) return fail(queued.take_error());
      lap();  // time spent waiting for the writer: in t_write
    }
    if (o.interrupt && o.interrupt->load()) break;
  }
  if (Status written = writer.finish(); !written.ok()) return fail(written.take_error());
  report.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  report.interrupted = o.interrupt && o.interrupt->load();
  if (shard_file) {
    // An interrupted shard leaves no file: it is simply run again.
    if (report.interrupted) return report;
    SF_TRY(shard_file->commit());
    return report;
  }
  SF_TRY(finish_job(corpus, report.job_id, report.interrupted ? "interrupted" : "done", report));
  return report;
}

}  // namespace stylefill::enhance
