#include "stylefill/enhance/run.hpp"

#include <omp.h>

#include <algorithm>
#include <cassert>
#include <chrono>
#include <map>
#include <optional>
#include <set>

#include "stylefill/base/sha256.hpp"
#include "stylefill/corpus/encoding.hpp"
#include "stylefill/corpus/export.hpp"
#include "stylefill/corpus/lock.hpp"
#include "stylefill/library/library.hpp"
#include "stylefill/enhance/provenance.hpp"
#include "stylefill/library/synthesize.hpp"
#include "stylefill/generated/version.hpp"
#include "stylefill/transfer/settings_json.hpp"
#include "clip_sink.hpp"
#include "jobs.hpp"
#include "round_writer.hpp"
#include "schedule.hpp"

namespace stylefill::enhance {

namespace {

using Clock = std::chrono::steady_clock;

// The shard file's header for this run.
ShardHeader shard_header(const EnhanceOptions& o, const std::string& state, const std::string& plan_hash,
                         const std::vector<std::pair<std::string, std::string>>& replaced,
                         const std::vector<std::int64_t>& removed) {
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
  h.removed_clips = removed;
  return h;
}

// One round's results, handed to the writer thread: encoded and hashed by the workers,
// so the writer only talks to SQLite. The synthesizer goes with its group, so the round
// keeps its database.
struct Round {
  std::vector<WorkItem> items;
  std::vector<std::string> content_hashes;
  std::vector<std::vector<unsigned char>> blobs;
  std::vector<Result<transfer::ClipResult>> results;
  std::shared_ptr<const transfer::StyleDb> db;
  std::string db_digest;  // style_database_digest of the clips db was built from
};

// A fill, stage by stage: open (lock, library, plan), schedule, count the work, then per
// style group build its database and stylize its items in rounds, each round written by
// the writer thread into the sink while the next one is stylized. The report's timings
// follow the stages.
class Fill {
 public:
  Fill(corpus::Corpus& corpus, const EnhanceOptions& o) : corpus_(corpus), o_(o), sharded_(o.shard.has_value()) {}

  Result<EnhanceReport> run() {
    SF_TRY(open());
    schedule();
    std::unique_ptr<ClipSink> sink;
    if (sharded_ && !o_.dry_run) {
      SF_ASSIGN(sink, open_shard_file());
    }
    if (o_.explain_clip) return explain();
    if (o_.dry_run) return done();
    const bool removes = o_.filter.refresh && !report_.plan.removed().empty() && !sharded_;
    if ((report_.cells_planned == 0 || work_.groups.empty()) && !removes) {
      if (sink) SF_TRY(sink->finish(report_));  // an empty shard still counts towards the set
      SF_TRY(write_cache_rows());  // what open() analysed serves the next run
      return done();
    }
    count_work();
    if (!sink) sink = corpus_sink(corpus_, o_, report_.plan);
    if (Status st = sink->begin(report_); !st.ok()) return failed(*sink, st.take_error());
    if (Status st = stylize_and_write(*sink); !st.ok()) return failed(*sink, st.take_error());
    report_.seconds = elapsed();
    report_.interrupted = interrupted();
    SF_TRY(sink->finish(report_));
    return done();
  }

 private:
  bool interrupted() const { return o_.interrupt && o_.interrupt->load(); }
  EnhanceReport done() {
    report_.cache = library_->cache_counts();
    return std::move(report_);
  }
  // The analysis-cache rows the library computed since the last call, written in one
  // transaction (none unless this run may write the cache).
  Status write_cache_rows() {
    const std::vector<library::CacheRow> rows = library_->take_cache_rows();
    return library::write_cache_rows(corpus_, rows);
  }
  double elapsed() const { return std::chrono::duration<double>(Clock::now() - t0_).count(); }
  // Seconds since the last lap.
  double lap() {
    const auto now = Clock::now();
    const double s = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    return s;
  }
  Error failed(ClipSink& sink, Error e) {
    report_.seconds = elapsed();
    sink.abandon(report_);
    return e;
  }

  // Stage 1: a run that writes the corpus takes its writer lock (a dry run writes
  // nothing and runs beside a writer, like plan); a shard only reads, in one snapshot,
  // so a writer committing meanwhile cannot make its plan, state digest and clips
  // disagree. Then the library in stages (references and neutral clips now, each
  // style's clips when its group runs) and the plan.
  Status open() {
    if (sharded_ && (o_.shard->index < 1 || o_.shard->index > o_.shard->count))
      return make_error(ErrorCode::usage, "shard index out of range");
    if (o_.explain_clip && (!o_.dry_run || sharded_))
      return make_error(ErrorCode::usage, "explaining a clip is a dry run of one fill, not of a shard");
    if (sharded_ && !o_.dry_run && o_.shard_output.empty())
      return make_error(ErrorCode::usage, "a shard needs an output file (--output SHARD.db)");
    if (!o_.dry_run && !sharded_) {
      SF_ASSIGN(corpus::WriterLock held, corpus::WriterLock::acquire(corpus_.path(), "enhance"));
      lock_.emplace(std::move(held));
      SF_TRY(close_stale_jobs(corpus_));
    }
    lap();
    if (sharded_) {
      SF_ASSIGN(corpus::sql::ReadTransaction tx, corpus::sql::ReadTransaction::begin(corpus_.database()));
      snapshot_.emplace(std::move(tx));
    }
    SF_ASSIGN(const std::string neutral, library::neutral_style_of(corpus_));
    const library::CacheMode cache = !o_.analysis_cache           ? library::CacheMode::off
                                     : o_.dry_run || sharded_ ? library::CacheMode::read
                                                              : library::CacheMode::read_write;
    SF_ASSIGN(library_, library::StagedLibrary::open(corpus_, o_.settings.motion, neutral, cache));
    report_.t_library = lap();
    SF_ASSIGN(report_.plan, make_plan(corpus_, library_->clips(), o_.filter, o_.settings, &spectra_,
                                         o_.threads > 0 ? o_.threads : omp_get_max_threads()));
    report_.t_plan = lap();
    if (o_.filter.refresh && !o_.dry_run) SF_TRY(refuse_newer_engine());
    for (const auto& c : report_.plan.cells) (c.unfillable.empty() ? report_.cells_planned : report_.cells_unfillable) += 1;
    return {};
  }

  // A refresh would remake a clip of a newer fill engine with this older one: refused.
  Status refuse_newer_engine() const {
    for (const StaleCell& cell : report_.plan.stale)
      for (const StaleClip& c : cell.clips)
        if (std::count(c.reasons.begin(), c.reasons.end(), StaleReason::engine_newer) > 0)
          return make_error(ErrorCode::conflict,
                            "clip " + std::to_string(c.id) + " (" + c.name + ") was made by a newer stylefill (its "
                            "fill engine is newer than this one's, " + std::to_string(kFillEngine) +
                            "); refresh with that one",
                            corpus_.path());
    return {};
  }

  // Stage 2: the work items, grouped and numbered (schedule.hpp); a shard keeps its own.
  void schedule() {
    const Plan& plan = report_.plan;
    if (sharded_) shard_of_ = assign_shards(plan, o_.shard->count);
    work_ = schedule_work(plan, library_->clips(), shard_of_);
    if (sharded_) {
      for (const ShardItem& it : work_.all_items)
        if (it.shard == o_.shard->index) report_.shard_items.push_back(it);
      keep_shard(work_, shard_of_, o_.shard->index);
    }
  }

  // What the progress callback and the report count: cells and frames still to write,
  // clips already written by an earlier run.
  void count_work() {
    const Plan& plan = report_.plan;
    remaining_.assign(plan.cells.size(), 0);
    for (const WorkGroup& g : work_.groups)
      for (const WorkItem& it : g.items) ++remaining_[it.cell];
    for (std::size_t ci = 0; ci < plan.cells.size(); ++ci) {
      const auto& c = plan.cells[ci];
      if (!c.unfillable.empty() || (sharded_ && shard_of_[ci] != o_.shard->index)) continue;
      ++progress_.cells_total;
      progress_.frames_total += c.expected_frames;
      for (const auto& in : c.inputs) report_.clips_resumed += in.done ? 1 : 0;
      if (remaining_[ci] == 0) ++progress_.cells_done;
    }
  }

  // A shard's file, created before any work so that an empty shard still counts.
  Result<std::unique_ptr<ClipSink>> open_shard_file() {
    SF_ASSIGN(const std::string state, corpus_state_digest(corpus_));
    const auto replaced = replaced_cells(report_.plan);
    const std::vector<std::int64_t> removed = o_.filter.refresh ? report_.plan.removed() : std::vector<std::int64_t>{};
    SF_ASSIGN(std::unique_ptr<ClipSink> sink,
              shard_sink(o_.shard_output,
                         shard_header(o_, state, plan_digest(work_.all_items, replaced, removed), replaced, removed),
                         work_.all_items));
    report_.shard_path = o_.shard_output;
    return sink;
  }

  // Stage 3: per group, the style's clips and its database; then its items in rounds of
  // batch_clips (bounding the results held at once), each written on the writer thread
  // while the next is stylized. Rounds are written in plan order.
  Status stylize_and_write(ClipSink& sink) {
    corpus::ClipFilter f;
    f.origin = corpus::Origin::captured;
    SF_ASSIGN(const std::vector<corpus::ClipRecord> captured, corpus_.list_clips(f));
    captured_count_ = static_cast<int>(captured.size());
    digest_ = corpus::corpus_digest(captured);
    settings_digest_ = settings_digest(o_.settings);
    // The worker count goes to the parallel regions as num_threads: a library does not
    // change the process's OpenMP default (cmd/ may).
    threads_ = o_.threads > 0 ? o_.threads : omp_get_max_threads();
    RoundWriter writer;  // joined before the state its rounds read goes
    // The analysis-cache rows of the library, each batch committed by the writer
    // between rounds (derived data: a crash loses at most a batch, recomputed next time).
    auto queue_cache_rows = [&]() -> Status {
      auto rows = std::make_shared<const std::vector<library::CacheRow>>(library_->take_cache_rows());
      if (rows->empty()) return {};
      return writer.push([this, rows]() { return library::write_cache_rows(corpus_, *rows); });
    };
    if (Status st = queue_cache_rows(); !st.ok()) return finish_writer(writer, st.take_error());
    std::string loaded_style;
    for (const WorkGroup& group : work_.groups) {
      lap();
      if (group.style != loaded_style) {  // one style's groups are consecutive
        if (!loaded_style.empty()) library_->release(loaded_style);
        if (Status st = library_->load(group.style, keep_spectra_for(group.style)); !st.ok())
          return finish_writer(writer, st.take_error());
        if (Status st = queue_cache_rows(); !st.ok()) return finish_writer(writer, st.take_error());
        loaded_style = group.style;
        report_.t_library += lap();
      }
      auto synth = synthesizer_for(group);
      if (!synth.ok()) return finish_writer(writer, synth.take_error());
      {
        std::vector<const transfer::LibraryClip*> kept;
        for (const transfer::LibraryClip& c : (*synth)->db().clips()) kept.push_back(&c);
        db_digest_ = style_database_digest(kept);
      }
      report_.t_style_db += lap();
      const std::size_t batch = static_cast<std::size_t>(std::max(1, o_.batch_clips));
      for (std::size_t b0 = 0; b0 < group.items.size() && !interrupted(); b0 += batch) {
        const std::span<const WorkItem> items(group.items.data() + b0, std::min(batch, group.items.size() - b0));
        auto round = stylize_round(**synth, items);
        if (!round.ok()) return finish_writer(writer, round.take_error());
        report_.t_stylize += lap();
        Status queued = writer.push([this, &sink, r = *round]() { return write_round(*r, sink); });
        if (!queued.ok()) return finish_writer(writer, queued.take_error());
        lap();  // time spent waiting for the writer: in t_write
      }
      if (interrupted()) break;
    }
    return writer.finish();
  }

  // Why a stale clip's weights cannot be recomputed, and what to do.
  static std::string why_unexplainable(const std::vector<StaleReason>& reasons) {
    auto has = [&](StaleReason r) { return std::count(reasons.begin(), reasons.end(), r) > 0; };
    if (has(StaleReason::engine_newer)) return "a newer stylefill made it; explain it with that one";
    if (has(StaleReason::unrecorded))
      return "its provenance records no inputs (version 1), so nothing says what it was made from; enhance --refresh "
             "makes it again";
    if (reasons.size() == 1 && has(StaleReason::engine))
      return "an older stylefill made it, and this one writes other bytes for the same inputs; enhance --refresh makes "
             "it again";
    return "the corpus has changed since it was made (the reasons above), so recomputing it would not give its "
           "weights; enhance --refresh makes it again";
  }

  // explain_clip: its item stylized again on its own, with the complete list of the
  // clips its database gave weight to. A stale clip's inputs are gone: refused.
  Result<EnhanceReport> explain() {
    for (const StaleCell& cell : report_.plan.stale)
      for (const StaleClip& c : cell.clips)
        if (c.id == o_.explain_clip)
          return make_error(ErrorCode::conflict,
                            "clip " + std::to_string(c.id) + " (" + c.name + ") is stale (" + reasons_json(c.reasons).dump() +
                                "): " + why_unexplainable(c.reasons),
                            corpus_.path());
    threads_ = o_.threads > 0 ? o_.threads : omp_get_max_threads();
    for (const WorkGroup& group : work_.groups)
      for (const WorkItem& it : group.items) {
        if (it.target->id != o_.explain_target) continue;
        SF_TRY(library_->load(group.style));
        SF_ASSIGN(const std::unique_ptr<library::StyleSynthesizer> synth, synthesizer_for(group));
        SF_ASSIGN(const std::shared_ptr<Round> round, stylize_round(*synth, std::span<const WorkItem>(&it, 1)));
        if (!round->results[0].ok()) return round->results[0].take_error();
        const std::vector<ClipUse> uses = clip_uses(synth->db(), *round->results[0]);
        Recomputed r;
        r.content_hash = round->content_hashes[0];
        r.used = r.listed = nlohmann::json::array();
        for (const ClipUse& u : uses) r.used.push_back(use_json(synth->db(), u));
        const std::vector<std::size_t> listed = listed_uses(uses);
        for (std::size_t i : listed) r.listed.push_back(r.used[i]);
        r.uses = uses_summary(synth->db(), uses, listed);
        report_.explained = std::move(r);
        return done();
      }
    return make_error(ErrorCode::not_found,
                      "clip " + std::to_string(o_.explain_clip) + ": the plan of its cell has no input for the neutral clip " +
                          std::to_string(o_.explain_target) + " it was made from",
                      corpus_.path());
  }

  // Provenance's `volatile.replaces` for the stale clip `id` of the plan.
  nlohmann::json replaces_json(std::int64_t id) const {
    for (const StaleCell& cell : report_.plan.stale)
      for (const StaleClip& c : cell.clips)
        if (c.id == id) return {{"clip_id", c.id}, {"content_hash", c.hash}, {"reasons", reasons_json(c.reasons)}};
    assert(!"a planned input replaces a clip the plan does not list as stale");
    return nullptr;
  }

  // Joins the writer (it writes what was queued) and returns `e`: the error that stopped
  // the loop, which is the writer's own when it came back from push().
  static Status finish_writer(RoundWriter& writer, Error e) {
    (void)writer.finish();
    return e;
  }

  // For the core blend, what load(style) keeps of the style's clips instead of their
  // DOFs (transfer::keep_spectra): per skeleton, their spectra on its database's layout
  // and on the DOFs its targets have that the layout lacks. Null for the windowed
  // methods and the other selections, which read the DOFs.
  library::StagedLibrary::OnDecomposed keep_spectra_for(const std::string& style) {
    if (transfer::uses_windows(o_.settings.method) || o_.settings.selection != transfer::SourceSelection::blend) return {};
    auto on = std::make_shared<std::map<std::string, transfer::SpectraLayouts>>();
    auto read = std::make_shared<std::set<std::int64_t>>();  // the clips a database of the style reads
    for (const WorkGroup& g : work_.groups) {
      if (g.style != style) continue;
      transfer::SpectraLayouts& l = (*on)[g.skeleton];
      const auto from = style_database_clips(library_->clips(), report_.plan.neutral, style, g.skeleton);
      for (const transfer::LibraryClip* c : from) read->insert(c->id);
      l.layout = transfer::StyleDb::layout_of(from, report_.plan.neutral, style);
      for (const WorkItem& it : g.items) {
        if (it.target->motion->dofs == l.layout) continue;
        for (const motion::DofInfo& d : it.target->motion->dofs)
          if (std::find(l.layout.begin(), l.layout.end(), d) == l.layout.end() &&
              std::find(l.extra.begin(), l.extra.end(), d) == l.extra.end())
            l.extra.push_back(d);
      }
    }
    return [this, on, read](std::span<transfer::LibraryClip* const> chunk) {
      for (const auto& [skeleton, layouts] : *on) {
        std::vector<transfer::LibraryClip*> of;
        for (transfer::LibraryClip* c : chunk)
          if (c->skeleton == skeleton && read->count(c->id)) of.push_back(c);
        if (!of.empty()) transfer::keep_spectra(of, layouts, *plans_, threads_);
      }
    };
  }

  // The database of one group: the neutral clips and the style's of its skeleton.
  Result<std::unique_ptr<library::StyleSynthesizer>> synthesizer_for(const WorkGroup& group) {
    const std::vector<const transfer::LibraryClip*> from =
        style_database_clips(library_->clips(), report_.plan.neutral, group.style, group.skeleton);
    std::vector<transfer::LibraryClip> clips;
    for (const transfer::LibraryClip* c : from) clips.push_back(*c);
    std::vector<int> lengths;
    for (const WorkItem& it : group.items) lengths.push_back(it.target->motion->frame_count);
    return library::StyleSynthesizer::build(std::move(clips), report_.plan.neutral, group.style, o_.settings, lengths,
                                            threads_, plans_, &spectra_);
  }

  // Prepares the round's targets not prepared yet (their channels read from SQLite on
  // this thread, then in parallel), and stylizes, encodes and hashes the round.
  Result<std::shared_ptr<Round>> stylize_round(const library::StyleSynthesizer& synthesizer, std::span<const WorkItem> items) {
    std::vector<const transfer::LibraryClip*> fresh;
    std::vector<std::shared_ptr<const motion::Animation>> loaded;
    for (const WorkItem& it : items) {
      const transfer::LibraryClip* t = it.target;
      if (prepared_.count(t->id) || std::find(fresh.begin(), fresh.end(), t) != fresh.end()) continue;
      SF_ASSIGN(motion::Animation a, corpus_.load_animation(t->id));
      fresh.push_back(t);
      loaded.push_back(std::make_shared<const motion::Animation>(std::move(a)));
    }
    std::vector<std::optional<Result<transfer::PreparedTarget>>> made(fresh.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads_)
    for (int k = 0; k < static_cast<int>(fresh.size()); ++k)
      made[k] = transfer::prepare_target(loaded[k], o_.settings, fresh[k]->motion->reference, fresh[k]->motion,
                                         plans_.get(), &spectra_);
    for (std::size_t k = 0; k < fresh.size(); ++k) {
      if (!made[k]->ok()) return made[k]->take_error();
      prepared_.emplace(fresh[k]->id, std::move(**made[k]));
    }
    std::vector<const transfer::PreparedTarget*> targets;
    for (const WorkItem& it : items) targets.push_back(&prepared_.at(it.target->id));
    auto round = std::make_shared<Round>();
    const std::size_t n = items.size();
    round->items.assign(items.begin(), items.end());
    round->content_hashes.resize(n);
    round->blobs.resize(n);
    round->db = synthesizer.db_ptr();
    round->db_digest = db_digest_;
    round->results = synthesizer.run(targets, [&](int i, const transfer::ClipResult& r) {
      const motion::Animation& a = r.animation;
      round->blobs[i] = corpus::encode_frames(a);
      round->content_hashes[i] = corpus::content_hash(corpus::skeleton_hash(*a.skeleton), a.frame_time, a.frame_count,
                                                      a.skeleton->channel_count(), round->blobs[i]);
    });
    return round;
  }

  // On the writer thread: the round's results, with their provenance, to the sink in
  // one commit (up to the first failed result or an interrupt: it stops between clips);
  // then, for the clips stored, the counts and the progress callback.
  Status write_round(Round& round, ClipSink& sink) {
    const auto w0 = Clock::now();
    const Plan& plan = report_.plan;
    std::vector<GeneratedClip> clips;
    std::optional<Error> failed_result;
    for (std::size_t i = 0; i < round.items.size() && !interrupted(); ++i) {
      auto& res = round.results[i];
      const WorkItem& it = round.items[i];
      const PlanCell& cell = plan.cells[it.cell];
      const PlannedInput& in = cell.inputs[it.input];
      if (!res.ok()) {
        Error e = res.take_error();
        e.message = "stylizing clip " + std::to_string(in.id) + " (" + in.name + ") as '" + cell.style + "': " + e.message;
        failed_result = std::move(e);
        break;
      }
      const transfer::ClipResult& r = *res;
      ProvenanceInput pin;
      pin.name = generated_name(in.name, cell.style);
      pin.action = cell.action;
      pin.style = cell.style;
      pin.take = generated_take(in.take);
      pin.content_hash = round.content_hashes[i];
      pin.frames = r.animation.frame_count;
      pin.fps = r.animation.fps();
      pin.target = it.target;
      pin.db = round.db.get();
      pin.result = &r;
      pin.settings = &o_.settings;
      pin.corpus_digest = digest_;
      pin.captured_clips = captured_count_;
      pin.inputs = {target_digest(*it.target), round.db_digest, rotation_reference_digest(*it.target->motion->reference),
                    settings_digest_, kFillEngine};
      if (in.replaces != 0) pin.replaces = replaces_json(in.replaces);
      pin.job_id = report_.job_id;
      pin.created_at = utc_now();
      GeneratedClip& g = clips.emplace_back();
      g.seq = it.seq;
      g.labels = {pin.name, pin.action, pin.style, pin.take};
      g.animation = &r.animation;
      g.frames = &round.blobs[i];
      g.content_hash = pin.content_hash;
      g.provenance = provenance_.text(pin, round.db);
      g.source_name = in.name;
    }
    std::size_t stored = 0;
    const Status written = clips.empty() ? Status{} : sink.write(clips, stored);
    for (std::size_t i = 0; i < stored; ++i) {
      const WorkItem& it = round.items[i];
      const int frames = clips[i].animation->frame_count;
      ++report_.clips_written;
      report_.frames_written += frames;
      progress_.frames_done += frames;
      if (--remaining_[it.cell] == 0) {
        ++progress_.cells_done;
        ++report_.cells_filled;
      }
      progress_.seconds = elapsed();
      if (o_.progress) o_.progress(progress_);
    }
    round.results.clear();  // the round's clips are written: free them now
    round.blobs.clear();
    report_.t_write += std::chrono::duration<double>(Clock::now() - w0).count();
    if (!written.ok()) return written;
    if (failed_result) return *failed_result;
    return {};
  }

  corpus::Corpus& corpus_;
  const EnhanceOptions& o_;
  const bool sharded_;
  const Clock::time_point t0_ = Clock::now();
  Clock::time_point last_ = t0_;
  EnhanceReport report_;
  std::optional<corpus::WriterLock> lock_;
  std::optional<corpus::sql::ReadTransaction> snapshot_;
  std::unique_ptr<library::StagedLibrary> library_;
  std::vector<int> shard_of_;
  WorkSchedule work_;
  std::vector<int> remaining_;  // per cell: items not written yet
  Progress progress_;
  std::string digest_;  // of the captured clips, for provenance
  std::string settings_digest_, db_digest_;  // provenance's inputs: the settings', the current group's database's
  int captured_count_ = 0;
  int threads_ = 1;
  // Each neutral clip is stylized once per style: its DOFs (the library's), analysis,
  // root path, contacts and skate are prepared once, on first use, and reused.
  std::map<std::int64_t, transfer::PreparedTarget> prepared_;
  // One set of FFT plans for every group (each clip length is planned once), and the
  // neutral clips' spectra, which every style's database and every target reads.
  std::shared_ptr<spectral::FftPlans> plans_ = std::make_shared<spectral::FftPlans>();
  transfer::SpectrumCache spectra_;
  ProvenanceWriter provenance_;  // on the writer thread
};

}  // namespace

Result<EnhanceReport> run_enhance(corpus::Corpus& corpus, const EnhanceOptions& o) { return Fill(corpus, o).run(); }

}  // namespace stylefill::enhance
