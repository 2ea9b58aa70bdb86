// stylefill enhance: fill every missing cell of a corpus and write the clips back.
#include <omp.h>
#include <signal.h>
#include <sqlite3.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <string_view>

#include "commands.hpp"
#include "test_hook.hpp"
#include "stylefill/base/interrupt.hpp"
#include "stylefill/enhance/run.hpp"
#include "stylefill/transfer/settings_json.hpp"

namespace stylefill::cli {

namespace {

struct EnhanceOptions {
  std::string db, config, method, shard, output;
  std::vector<std::string> styles, actions;
  int threads = 0;
  int max_clips_per_cell = 0;
  int batch_clips = enhance::EnhanceOptions{}.batch_clips;
  bool dry_run = false, regenerate = false, refresh = false, check = false, quiet = false, timings = false,
       no_cache = false;
};

// The hint every run that leaves stale clips behind prints.
void stale_hint(const enhance::Plan& plan, const std::string& db) {
  if (plan.stale.empty()) return;
  std::cout << "note: " << plan.stale_clips() << " generated clips in " << plan.stale.size()
            << " cells are stale (their inputs changed): stylefill plan " << db << " lists them, stylefill enhance "
            << db << " --refresh makes them again\n";
}

// --check: what a refresh would do, and the verdict (0: nothing; 1: cells or clips to do).
int print_check(const enhance::EnhanceReport& r) {
  const int stale = r.plan.stale_clips();
  const bool clean = r.cells_planned == 0 && stale == 0;
  std::cout << "check: " << (clean ? "up to date" : "not up to date") << ": " << r.cells_planned
            << " cells to fill or refresh, " << stale << " stale clips in " << r.plan.stale.size() << " cells, "
            << r.cells_unfillable << " cells cannot be filled\n";
  print_stale(r.plan, std::cout);
  return clean ? kExitOk : kExitFailure;
}

void draw_progress(const enhance::Progress& p, bool tty) {
  static double last = -1e9;
  if (!tty && p.seconds - last < 2.0 && p.cells_done < p.cells_total) return;
  last = p.seconds;
  const double fps = p.seconds > 0 ? p.frames_done / p.seconds : 0;
  const double eta = fps > 0 ? (p.frames_total - p.frames_done) / fps : 0;
  if (tty) {
    const int width = 30;
    const int filled = p.frames_total ? static_cast<int>(width * p.frames_done / p.frames_total) : width;
    std::fprintf(stderr, "\r[%-*s] cells %d/%d  %.0f frames/s  ETA %.0f s ", width, std::string(filled, '#').c_str(),
                 p.cells_done, p.cells_total, fps, eta);
    if (p.cells_done == p.cells_total) std::fprintf(stderr, "\n");
  } else {
    std::fprintf(stderr, "enhance: cells %d/%d, frames %lld/%lld, %.0f frames/s, ETA %.0f s\n", p.cells_done,
                 p.cells_total, p.frames_done, p.frames_total, fps, eta);
  }
}

// Test hook (test_hook.hpp) for the crash and concurrency tests:
//   kill-after-clip:N  SIGKILL right after this run's N-th clip is committed (with the
//                      rest of its round: clips are committed a round at a time);
//   kill-in-clip:N     SIGKILL while the next write transaction (the round after clip
//                      N's, or the job record after the last clip) commits, before any
//                      of it is durable;
//   stop-after-clip:N  SIGSTOP after the N-th clip (holding the lock, job running), for
//                      a test to act on a paused run and SIGCONT it.
// In a shard, "committed" means written to the shard's temporary file.
struct TestHook {
  int signal = 0;
  bool in_transaction = false;
  long long clips = 0;
};

std::optional<TestHook> enhance_test_hook() {
  const auto spec = test_hook_from_env({"kill-after-clip", "kill-in-clip", "stop-after-clip"});
  if (!spec) return std::nullopt;
  TestHook h;
  h.signal = spec->kind == "stop-after-clip" ? SIGSTOP : SIGKILL;
  h.in_transaction = spec->kind == "kill-in-clip";
  h.clips = spec->count;
  return h;
}

extern "C" int kill_in_commit(void*) {
  ::raise(SIGKILL);
  return 1;
}

// Wraps the progress callback so that it counts committed clips and fires the hook.
void arm_test_hook(enhance::EnhanceOptions& eo, corpus::Corpus& corpus, const TestHook& hook) {
  auto inner = std::move(eo.progress);
  sqlite3* db = corpus.database().handle();
  auto fire = [db, hook] {
    if (hook.in_transaction)
      sqlite3_commit_hook(db, kill_in_commit, nullptr);
    else
      ::raise(hook.signal);
  };
  if (hook.clips == 0) fire();
  eo.progress = [inner, fire, hook, n = 0LL](const enhance::Progress& p) mutable {
    if (inner) inner(p);
    if (++n == hook.clips) fire();
  };
}

// A shard's items (dry run) or what it wrote.
void print_timings(const enhance::EnhanceReport& r) {
  std::cout << "timings (s): library " << r.t_library << ", plan " << r.t_plan << ", style databases " << r.t_style_db
            << ", stylize " << r.t_stylize << ", write " << r.t_write << '\n';
  const library::CacheCounts& c = r.cache;
  std::cout << "analysis cache: DOFs of " << c.dofs_hits << " clips reused, " << c.dofs_computed << " computed ("
            << c.dofs_stale << " stale, " << c.dofs_damaged << " damaged), " << c.dofs_staged
            << " stored; rotation references: " << c.reference_clips_reused << " clips' sums reused, "
            << c.reference_clips_read << " clips read\n";
}

int print_shard(const enhance::EnhanceReport& r, const enhance::ShardSpec& spec, bool dry_run, bool timings) {
  long long frames = 0;
  for (const auto& it : r.shard_items)
    for (const auto& c : r.plan.cells)
      if (c.action == it.action && c.style == it.style)
        for (const auto& in : c.inputs)
          if (in.id == it.input_id) frames += in.frames;
  const std::string name = "shard " + std::to_string(spec.index) + "/" + std::to_string(spec.count);
  if (dry_run) {
    std::cout << "dry run: " << name << " has " << r.shard_items.size() << " items (" << frames
              << " frames); nothing written\n";
    for (const auto& it : r.shard_items)
      std::cout << "  item " << it.seq << ": " << it.action << "/" << it.style << " from clip " << it.input_id << '\n';
    return kExitOk;
  }
  if (r.interrupted) {
    std::cout << "interrupted: " << name << " wrote no file; run it again\n";
    return kExitInterrupted;
  }
  std::cout << name << ": wrote " << r.clips_written << " clips (" << r.frames_written << " frames) to "
            << r.shard_path << " in " << r.seconds << " s\n";
  if (timings) print_timings(r);
  return kExitOk;
}

int run_enhance(const EnhanceOptions& o) {
  enhance::EnhanceOptions eo;
  auto settings = transfer::settings_from_options(o.config, o.method);
  if (!settings.ok()) return report(settings.error());
  eo.settings = *settings;
  if (!o.config.empty()) eo.job_config_extra = nlohmann::json({{"config_file", o.config}}).dump();
  eo.filter = {o.styles, o.actions, o.regenerate, o.max_clips_per_cell};
  eo.filter.refresh = o.refresh || o.check;
  if (o.check && (o.dry_run || !o.shard.empty() || o.regenerate))
    return report(make_error(ErrorCode::usage, "--check writes nothing and plans the whole refresh: not with --dry-run, "
                                               "--shard or --regenerate"));
  if (o.refresh && o.regenerate)
    return report(make_error(ErrorCode::usage, "--refresh and --regenerate: --regenerate already remakes every "
                                               "generated clip of the selected cells"));
  eo.threads = o.threads;
  eo.batch_clips = o.batch_clips;
  eo.analysis_cache = !o.no_cache;
  // --threads is the process's choice: every OpenMP region of the run (library loading
  // and style databases too, not only the synthesis) uses it.
  if (o.threads > 0) omp_set_num_threads(o.threads);
  eo.dry_run = o.dry_run || o.check;
  if (!o.shard.empty()) {
    auto spec = enhance::parse_shard_spec(o.shard);
    if (!spec.ok()) return report(spec.error());
    eo.shard = *spec;
    eo.shard_output = o.output;
    if (o.output.empty() && !o.dry_run)
      return report(make_error(ErrorCode::usage, "--shard needs --output SHARD.db (the corpus is only read)"));
  } else if (!o.output.empty()) {
    return report(make_error(ErrorCode::usage, "--output is for --shard K/N; a plain enhance writes into the corpus"));
  }
  eo.interrupt = &interrupt_flag();
  const bool tty = ::isatty(STDERR_FILENO);
  if (!o.quiet) eo.progress = [tty](const enhance::Progress& p) { draw_progress(p, tty); };

  // A shard only reads the corpus: it may sit on a read-only (network) filesystem. A dry
  // run only reads it too (an older file is not upgraded, and is read without its cache).
  auto corpus = corpus::Corpus::open(o.db, eo.shard || o.dry_run ? corpus::OpenMode::read_only
                                                                  : corpus::OpenMode::read_write);
  if (!corpus.ok()) return report(corpus.error());
  // STYLEFILL_TEST_HOOK_SHARD=K confines the hook to shard K of a sharded fill (one
  // array task of a Slurm test dies, the others finish).
  const char* hook_shard = std::getenv("STYLEFILL_TEST_HOOK_SHARD");
  const bool hook_here = !hook_shard || (eo.shard && std::to_string(eo.shard->index) == hook_shard);
  if (const auto hook = enhance_test_hook(); hook && hook_here) arm_test_hook(eo, *corpus, *hook);
  install_interrupt_handlers();
  auto r = enhance::run_enhance(*corpus, eo);
  if (!r.ok()) return report(r.error());
  if (o.check) return print_check(*r);
  if (eo.shard) return print_shard(*r, *eo.shard, o.dry_run, o.timings);
  if (o.dry_run) {
    std::cout << "dry run: " << r->cells_planned << " cells would be filled (" << r->plan.total_frames()
              << " frames), " << r->cells_unfillable << " cannot be filled; nothing written\n";
    if (!o.refresh) stale_hint(r->plan, o.db);
    return kExitOk;
  }
  if (r->job_id == 0) {
    std::cout << "nothing to do: no missing cell can be filled (" << r->cells_unfillable
              << " unfillable); nothing written\n";
    stale_hint(r->plan, o.db);
    return kExitOk;
  }
  const double fps = r->seconds > 0 ? r->frames_written / r->seconds : 0;
  std::cout << (r->interrupted ? "interrupted: " : "") << "job " << r->job_id << ": filled " << r->cells_filled << " of "
            << r->cells_planned << " cells, wrote " << r->clips_written << " clips (" << r->frames_written
            << " frames)";
  if (r->clips_resumed) std::cout << ", " << r->clips_resumed << " already there from an earlier run";
  if (r->clips_replaced) std::cout << ", replaced " << r->clips_replaced << " generated clips";
  if (r->clips_refreshed) std::cout << ", " << r->clips_refreshed << " replacing stale clips of their take";
  if (r->clips_removed) std::cout << ", deleted " << r->clips_removed << " stale clips no input makes any more";
  std::cout << " in " << r->seconds << " s (" << static_cast<long long>(fps) << " frames/s)";
  if (r->cells_unfillable) std::cout << "; " << r->cells_unfillable << " cells cannot be filled (see stylefill plan)";
  std::cout << '\n';
  if (o.timings) print_timings(*r);
  if (!o.refresh) stale_hint(r->plan, o.db);
  return r->interrupted ? kExitInterrupted : kExitOk;
}

}  // namespace

void setup_enhance(CLI::App& app) {
  auto o = std::make_shared<EnhanceOptions>();
  CLI::App* sub = app.add_subcommand("enhance", "Fill the missing action x style cells of a corpus");
  sub->add_option("db", o->db, "Corpus database")->required();
  sub->add_option("--styles", o->styles, "Only these styles (comma-separated)")->delimiter(',');
  sub->add_option("--actions", o->actions, "Only these actions (comma-separated)")->delimiter(',');
  sub->add_option("--method", o->method, "core, windowed, generalized or segmented");
  sub->add_option("--threads", o->threads, "Worker threads (default: all cores)")->check(CLI::Range(1, 256));
  sub->add_option("--config", o->config, "Transfer settings JSON (schemas/transfer-config.schema.json)")->check(CLI::ExistingFile);
  sub->add_option("--batch-clips", o->batch_clips,
                  "Clips stylized, then committed together, per round (default 32): a crash loses at most one "
                  "round, which a rerun redoes; any value gives the same bytes")
      ->check(CLI::Range(1, 100000));
  sub->add_option("--max-clips-per-cell", o->max_clips_per_cell, "Stylize at most K neutral clips per cell")->check(CLI::NonNegativeNumber);
  sub->add_flag("--dry-run", o->dry_run, "Plan only; write nothing (with --shard: list the shard's items)");
  sub->add_option("--shard", o->shard, "Run only shard K of N (K/N, 1-based); the corpus is only read");
  sub->add_option("--output", o->output, "The shard file to write (with --shard); merge them with stylefill merge");
  sub->add_flag("--regenerate", o->regenerate, "Replace the generated clips of the selected cells");
  sub->add_flag("--refresh", o->refresh,
                "Also make the stale generated clips again (each replaces its take's old clip) and delete those no "
                "input makes any more");
  sub->add_flag("--check", o->check,
                "Write nothing: exit 0 when no fillable cell is missing and no generated clip is stale, else 1, "
                "listing what a --refresh would do");
  sub->add_flag("--quiet", o->quiet, "No progress output");
  sub->add_flag("--timings", o->timings, "Print where the wall time went, and what the analysis cache gave");
  sub->add_flag("--no-cache", o->no_cache,
                "Neither read nor write the corpus's analysis cache (stylefill cache); the bytes are the same");
  sub->callback([o] { set_exit_code(run_enhance(*o)); });
}

}  // namespace stylefill::cli
