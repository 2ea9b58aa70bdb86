// The enhancement runner: fills the holes, deterministic across thread counts and
// reruns, idempotent, resumable after SIGKILL and SIGINT, locked against a second run,
// provenance that validates and names real clips.
#include <doctest/doctest.h>
#include <omp.h>
#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <set>
#include <thread>

#include "cli_support.hpp"
#include "corpus_support.hpp"
#include "db_support.hpp"
#include "enhance_support.hpp"
#include "stylefill/corpus/corpus.hpp"
#include "stylefill/corpus/coverage.hpp"
#include "stylefill/corpus/export.hpp"
#include "stylefill/corpus/importer.hpp"
#include "stylefill/corpus/labels.hpp"
#include "stylefill/corpus/lock.hpp"
#include "stylefill/library/library.hpp"
#include "stylefill/enhance/provenance.hpp"
#include "stylefill/enhance/run.hpp"
#include "stylefill/motion/procedural.hpp"

using namespace stylefill;
namespace fs = std::filesystem;

namespace {

corpus::Corpus open_rw(const fs::path& db) {
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_write);
  REQUIRE_MESSAGE(c.ok(), c.error().to_string());
  return std::move(c).value();
}

// (action, style, take) -> content hash of every clip of one origin.
std::map<std::string, std::string> hashes(const fs::path& db, corpus::Origin origin) {
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE_MESSAGE(c.ok(), c.error().to_string());
  corpus::ClipFilter f;
  f.origin = origin;
  std::map<std::string, std::string> out;
  const auto records = c->list_clips(f);
  REQUIRE(records.ok());
  for (const auto& r : *records) out[r.action + "/" + r.style + "/" + r.take] = r.hash;
  return out;
}

int count_rows(const fs::path& db, const std::string& sql) { return static_cast<int>(test::sql_count(db, sql)); }

enhance::EnhanceReport enhance_in_process(const fs::path& db, int threads, bool regenerate = false,
                                          int batch_clips = 32) {
  corpus::Corpus c = open_rw(db);
  enhance::EnhanceOptions o;
  o.threads = threads;
  o.batch_clips = batch_clips;
  o.filter.regenerate = regenerate;
  auto r = enhance::run_enhance(c, o);
  REQUIRE_MESSAGE(r.ok(), r.error().to_string());
  return std::move(r).value();
}

// Every provenance document: stable part keyed by clip take, plus checks that each
// names only clips that exist and carry the target style or the neutral style.
std::map<std::string, std::string> check_provenance(const fs::path& db) {
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(c.ok());
  const std::string neutral = c->neutral_style()->value_or("neutral");
  std::map<std::int64_t, corpus::ClipRecord> all;
  const auto records = c->list_clips();
  REQUIRE(records.ok());
  for (const auto& r : *records) all[r.id] = r;
  std::map<std::string, std::string> out;
  for (const auto& [id, rec] : all) {
    if (rec.origin != corpus::Origin::generated) continue;
    auto p = c->provenance(id);
    REQUIRE(p.ok());
    REQUIRE(p->has_value());
    const nlohmann::json& j = **p;
    CHECK(j["entity"]["content_hash"].get<std::string>() == rec.hash);
    CHECK(j["entity"]["style"].get<std::string>() == rec.style);
    const nlohmann::json& target = j["wasDerivedFrom"];
    const auto tid = target["id"].get<std::int64_t>();
    REQUIRE(all.count(tid));
    CHECK(all.at(tid).style == neutral);
    CHECK(all.at(tid).hash == target["content_hash"].get<std::string>());
    CHECK(all.at(tid).action == rec.action);
    double share_sum = 0, neutral_sum = 0;
    std::set<std::int64_t> seen;
    for (const auto& u : j["used"]) {
      const auto uid = u["id"].get<std::int64_t>();
      CHECK(seen.insert(uid).second);  // each input clip once
      REQUIRE(all.count(uid));
      const auto& used = all.at(uid);
      CHECK(used.origin == corpus::Origin::captured);
      CHECK(used.hash == u["content_hash"].get<std::string>());
      CHECK(used.action != rec.action);  // the style is learned from other actions
      if (u["role"] == "source_style") {
        CHECK(used.style == rec.style);
        share_sum += u["share"].get<double>();
      } else {
        CHECK(used.style == neutral);
        neutral_sum += u["share"].get<double>();
      }
    }
    CHECK(share_sum == doctest::Approx(1.0));
    CHECK(neutral_sum == doctest::Approx(1.0));
    out[rec.action + "/" + rec.style + "/" + rec.take] = enhance::stable_part(j).dump();
  }
  return out;
}

void validate_provenance_schema(const fs::path& db, const fs::path& dir) {
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(c.ok());
  corpus::ExportOptions eo;
  eo.generated_only = true;
  auto ex = corpus::export_corpus(*c, (dir / "export").string(), eo);
  REQUIRE_MESSAGE(ex.ok(), ex.error().to_string());
  const std::string cmd = "/usr/bin/python3 " + test::shell_quote(STYLEFILL_SOURCE_DIR "/scripts/validate-json.py") + " " +
                          test::shell_quote(STYLEFILL_SOURCE_DIR "/schemas/provenance.schema.json") + " --manifest " +
                          test::shell_quote(ex->manifest_path) + " > " + test::shell_quote((dir / "validate.log").string()) +
                          " 2>&1";
  const int rc = std::system(cmd.c_str());
  CHECK_MESSAGE(rc == 0, test::slurp(dir / "validate.log"));
}

// Waits until `count_sql` gives at least n (or the run ends).
void wait_for_rows(const fs::path& db, const std::string& count_sql, int n, test::Background& bg) {
  for (int i = 0; i < 12000 && bg.running(); ++i) {
    if (count_rows(db, count_sql) >= n) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

// Waits until the DB holds at least n generated clips (or the run ends).
void wait_for_generated(const fs::path& db, int n, test::Background& bg) {
  wait_for_rows(db, "SELECT count(*) FROM clips WHERE origin = 'generated'", n, bg);
}

}  // namespace

TEST_CASE("enhance (procedural): fills every hole, same hashes for 1 and 2 threads, second run writes nothing") {
  test::TempDir dir("enhance-proc");
  const fs::path a = dir.path / "a.db", b = dir.path / "b.db";
  make_procedural_corpus(a);
  fs::copy_file(a, b);
  const auto captured_before = hashes(a, corpus::Origin::captured);

  const int omp_default = omp_get_max_threads();
  const auto ra = enhance_in_process(a, 1);
  const auto rb = enhance_in_process(b, 2);
  CHECK(omp_get_max_threads() == omp_default);  // the library leaves the process's OpenMP default alone
  CHECK(ra.cells_planned == 6);  // kick and march x 3 styles
  CHECK(ra.cells_filled == 6);
  CHECK(ra.clips_written == 6);
  CHECK(rb.clips_written == 6);
  const auto ga = hashes(a, corpus::Origin::generated), gb = hashes(b, corpus::Origin::generated);
  CHECK(ga.size() == 6);
  CHECK(ga == gb);
  CHECK(hashes(a, corpus::Origin::captured) == captured_before);
  {
    auto c = corpus::Corpus::open(a.string(), corpus::OpenMode::read_only);
    auto cov = corpus::coverage(*c);
    REQUIRE(cov.ok());
    CHECK(cov->missing.empty());
  }
  // Provenance: names real clips of the right styles; identical bytes but for `volatile`.
  const auto pa = check_provenance(a), pb = check_provenance(b);
  CHECK(pa == pb);
  validate_provenance_schema(a, dir.path);
  // Idempotent.
  const auto again = enhance_in_process(a, 2);
  CHECK(again.job_id == 0);
  CHECK(again.clips_written == 0);
  CHECK(hashes(a, corpus::Origin::generated) == ga);
  CHECK(count_rows(a, "SELECT count(*) FROM jobs WHERE status = 'done'") == 1);
}

TEST_CASE("enhance (procedural): with several takes per source cell, provenance lists each input clip once") {
  // 3 source actions x 2 takes: 4 pairs per action, 12 pairs and 12 clips per style.
  test::TempDir dir("enhance-takes");
  const fs::path db = dir.path / "takes.db";
  make_procedural_corpus(db, 0, 3.0, 2);
  const auto r = enhance_in_process(db, 2);
  CHECK(r.clips_written == 6);
  check_provenance(db);  // each clip once, shares per role summing to 1
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(c.ok());
  corpus::ClipFilter f;
  f.origin = corpus::Origin::generated;
  const auto clips = c->list_clips(f);
  REQUIRE(clips.ok());
  REQUIRE(!clips->empty());
  for (const auto& rec : *clips) {
    const auto doc = c->provenance(rec.id);
    REQUIRE(doc.ok());
    REQUIRE(doc->has_value());
    const nlohmann::json& j = **doc;
    CHECK(j["wasGeneratedBy"]["style_database"]["pairs"] == 12);
    CHECK(j["used"].size() == 12);  // 6 neutral and 6 styled clips, not 2 per pair (24)
  }
  validate_provenance_schema(db, dir.path);
}

TEST_CASE("enhance (procedural): write rounds of 4 and of 1000 clips give the same bytes") {
  // kick and march with 5 takes: 18 clips per style, so rounds of 4 split every group.
  test::TempDir dir("enhance-rounds");
  const fs::path a = dir.path / "a.db", b = dir.path / "b.db";
  make_procedural_corpus(a, 5);
  fs::copy_file(a, b);
  const auto ra = enhance_in_process(a, 2, false, 4);
  const auto rb = enhance_in_process(b, 2, false, 1000);
  CHECK(ra.clips_written == 36);
  CHECK(rb.clips_written == 36);
  CHECK(test::all_content_hashes(a) == test::all_content_hashes(b));
  CHECK(check_provenance(a) == check_provenance(b));
  CHECK(test::sql_column(a, "SELECT id || ' ' || hash FROM clips ORDER BY id") ==
        test::sql_column(b, "SELECT id || ' ' || hash FROM clips ORDER BY id"));
}

TEST_CASE("library: the staged library gives the eager library's numbers, and loads and drops one style") {
  test::TempDir dir("library-staged");
  const fs::path db = dir.path / "c.db";
  make_procedural_corpus(db, 1, 3.0, 2);
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(c.ok());
  // The eager path eval uses: every clip in memory, one rotation_reference per topology.
  const auto captured = library::load_captured(*c);
  REQUIRE(captured.ok());
  const auto eager = library::build_library(*captured, {}, *library::neutral_style_of(*c), {}, c->path());
  REQUIRE(eager.ok());
  // The corpus fits the default budget: its channels are read once and kept; with no
  // budget every clip is read again by load(). The numbers are the same either way.
  for (const std::size_t budget : {library::StagedLibrary::kDefaultKeepBytes, std::size_t{0}}) {
    CAPTURE(budget);
    auto staged = library::StagedLibrary::open(*c, {}, "neutral", library::CacheMode::off, budget);
    REQUIRE_MESSAGE(staged.ok(), staged.error().to_string());
    library::StagedLibrary& lib = **staged;
    REQUIRE(lib.clips().size() == eager->size());
    const auto loaded = [&](const std::string& style) {
      int n = 0;
      for (const auto& x : lib.clips()) n += x.style == style && x.motion ? 1 : 0;
      return n;
    };
    CHECK(loaded("neutral") == 10);  // walk, wave, squat x 2 takes; kick, march x 2
    CHECK(loaded("tired") == 0);
    // open() reads only the reference's clips, the neutral ones, and decomposes them
    // from what it kept: none is left kept; a style's clips are read when it loads.
    CHECK(lib.kept_clips() == 0);
    REQUIRE(lib.load("tired").ok());
    CHECK(loaded("tired") == 6);
    CHECK(lib.kept_clips() == 0);
    CHECK(loaded("proud") == 0);
    REQUIRE(lib.load_all().ok());
    for (std::size_t i = 0; i < eager->size(); ++i) {
      const auto& e = (*eager)[i];
      const auto& s = lib.clips()[i];
      CAPTURE(e.name);
      CHECK(s.id == e.id);
      CHECK(s.skeleton == e.skeleton);
      REQUIRE(s.motion);
      CHECK(s.motion->values == e.motion->values);  // bit for bit: same reference, same order
      CHECK(s.motion->fixed_values == e.motion->fixed_values);
      for (std::size_t j = 0; j < e.motion->reference->joint.size(); ++j)
        CHECK(s.motion->reference->joint[j].coeffs() == e.motion->reference->joint[j].coeffs());
    }
    lib.release("tired");
    lib.release("neutral");  // every style needs them: kept
    CHECK(loaded("tired") == 0);
    CHECK(loaded("proud") == 6);
    CHECK(loaded("neutral") == 10);
    CHECK(lib.kept_clips() == 0);
    REQUIRE(lib.load("tired").ok());  // released, then loaded again: read from the corpus
    CHECK(loaded("tired") == 6);
  }
}

TEST_CASE("enhance: --regenerate replaces generated clips only, and the job record says how many") {
  test::TempDir dir("enhance-regen");
  const fs::path db = dir.path / "c.db";
  make_procedural_corpus(db);
  const auto captured = hashes(db, corpus::Origin::captured);
  enhance_in_process(db, 2);
  const auto first = hashes(db, corpus::Origin::generated);
  const auto r = enhance_in_process(db, 1, true);
  CHECK(r.clips_replaced == 6);
  CHECK(r.clips_written == 6);
  CHECK(hashes(db, corpus::Origin::generated) == first);  // same method, same bytes
  CHECK(hashes(db, corpus::Origin::captured) == captured);
  CHECK(count_rows(db, "SELECT count(*) FROM jobs WHERE json_extract(counts, '$.clips_replaced') = 6") == 1);
  CHECK(count_rows(db, "SELECT count(*) FROM provenance") == 6);  // no orphans
}

TEST_CASE("enhance: --regenerate deletes in its first round's commit, so a run that stores nothing keeps the clips it would replace") {
  test::TempDir dir("enhance-regen-nothing");
  const fs::path db = dir.path / "c.db";
  make_procedural_corpus(db);
  enhance_in_process(db, 2);
  const auto first = hashes(db, corpus::Origin::generated);
  REQUIRE(first.size() == 6);
  {
    corpus::Corpus c = open_rw(db);
    std::atomic<bool> stop{true};  // interrupted before the first round
    enhance::EnhanceOptions o;
    o.threads = 2;
    o.filter.regenerate = true;
    o.interrupt = &stop;
    auto r = enhance::run_enhance(c, o);
    REQUIRE_MESSAGE(r.ok(), r.error().to_string());
    CHECK(r->interrupted);
    CHECK(r->clips_written == 0);
    CHECK(r->clips_replaced == 0);
  }
  CHECK(hashes(db, corpus::Origin::generated) == first);
  CHECK(count_rows(db, "SELECT count(*) FROM provenance") == 6);
  // Rounds of 2 clips, interrupted once the first is stored: that commit deleted all 6
  // old clips (the new ones have the same content, so they could not go in beside them).
  {
    corpus::Corpus c = open_rw(db);
    std::atomic<bool> stop{false};
    enhance::EnhanceOptions o;
    o.threads = 1;
    o.batch_clips = 2;
    o.filter.regenerate = true;
    o.interrupt = &stop;
    o.progress = [&](const enhance::Progress&) { stop = true; };
    auto r = enhance::run_enhance(c, o);
    REQUIRE_MESSAGE(r.ok(), r.error().to_string());
    CHECK(r->interrupted);
    CHECK(r->clips_replaced == 6);
    CHECK(r->clips_written == 2);
  }
  const auto after = hashes(db, corpus::Origin::generated);
  CHECK(after.size() == 2);
  CHECK(std::includes(first.begin(), first.end(), after.begin(), after.end()));
}

TEST_CASE("enhance: a second enhance on the same corpus is refused while the first holds the lock") {
  test::TempDir dir("enhance-lock");
  const fs::path db = dir.path / "c.db";
  make_procedural_corpus(db);
  auto held = corpus::WriterLock::acquire(db.string(), "enhance");
  REQUIRE(held.ok());
  test::Background bg({"enhance", db.string(), "--quiet"}, dir.path / "second");
  CHECK(bg.wait() == 1);
  CHECK(test::slurp(dir.path / "second.err").find("another stylefill enhance is running") != std::string::npos);
  CHECK(count_rows(db, "SELECT count(*) FROM clips WHERE origin = 'generated'") == 0);
  // A dry run writes nothing and takes no lock, so it is not refused.
  const test::CliRun dry = test::run_cli({"enhance", db.string(), "--dry-run", "--quiet"}, dir.path / "dry");
  CHECK_MESSAGE(dry.code == 0, dry.err);
  CHECK_MESSAGE(dry.out.rfind("dry run: 6 cells would be filled", 0) == 0, dry.out);
  CHECK(count_rows(db, "SELECT count(*) FROM jobs") == 0);
  {
    corpus::Corpus c = open_rw(db);
    enhance::EnhanceOptions o;
    o.dry_run = true;
    const auto r = enhance::run_enhance(c, o);
    REQUIRE_MESSAGE(r.ok(), r.error().to_string());
    CHECK(r->cells_planned == 6);
    CHECK(r->job_id == 0);
  }
}

TEST_CASE("enhance: the test hook does nothing unless STYLEFILL_TEST_MODE=1 confirms it") {
  test::TempDir dir("enhance-hook");
  const fs::path db = test::synth_corpus(dir.path);
  const test::CliRun stray = test::run_cli({"enhance", db.string(), "--quiet"}, dir.path / "stray",
                                           {{"STYLEFILL_TEST_HOOK=kill-after-clip:1", "STYLEFILL_TEST_MODE=yes"}});
  CHECK_MESSAGE(stray.code == 0, stray.err);  // not killed: the hook was not confirmed
  CHECK(count_rows(db, "SELECT count(*) FROM clips WHERE origin = 'generated'") == 3);
  // The synth corpus's three cells are of three styles, so each round holds one clip and
  // "after clip 1's round" is after clip 1.
  const fs::path db2 = test::synth_corpus(dir.path / "armed");
  const test::CliRun killed = test::run_cli({"enhance", db2.string(), "--quiet"}, dir.path / "armed",
                                            {test::test_hook_env("kill-after-clip:1")});
  CHECK(killed.code == 128 + SIGKILL);
  CHECK(count_rows(db2, "SELECT count(*) FROM clips WHERE origin = 'generated'") == 1);
}

TEST_CASE("enhance (procedural): SIGKILL at several points, then a rerun, ends as an uninterrupted run") {
  test::TempDir dir("enhance-kill");
  const fs::path ref = dir.path / "ref.db";
  make_procedural_corpus(ref, 7, 6.0);  // kick and march: 8 takes each -> 48 clips
  const fs::path pristine = dir.path / "pristine.db";
  fs::copy_file(ref, pristine);
  enhance_in_process(ref, 2);
  const auto expected = hashes(ref, corpus::Origin::generated);
  REQUIRE(expected.size() == 48);
  for (int kill_after : {0, 1, 20, 47}) {
    CAPTURE(kill_after);
    const fs::path db = dir.path / ("k" + std::to_string(kill_after) + ".db");
    fs::copy_file(pristine, db);
    {
      // Rounds of 5 clips, so that commits (and kills) fall inside a cell of 8 takes.
      test::Background bg({"enhance", db.string(), "--quiet", "--threads", "1", "--batch-clips", "5"}, dir.path / "killed");
      if (kill_after > 0) wait_for_generated(db, kill_after, bg);
      bg.signal(SIGKILL);
      bg.wait();
    }
    test::check_corpus_consistent(db, /*settled=*/false);
    test::Background rerun({"enhance", db.string(), "--quiet", "--threads", "2"}, dir.path / "rerun");
    CHECK(rerun.wait() == 0);
    CHECK(hashes(db, corpus::Origin::generated) == expected);
    CHECK(test::all_content_hashes(db) == test::all_content_hashes(ref));
    CHECK(count_rows(db, "SELECT count(*) FROM provenance") == 48);
    test::check_corpus_consistent(db);
  }
}

TEST_CASE("enhance (procedural): SIGINT stops between clips with exit 130 and a rerun completes") {
  test::TempDir dir("enhance-int");
  const fs::path db = dir.path / "c.db";
  make_procedural_corpus(db, 7, 6.0);
  // Rounds of 5 clips: the interrupt can leave a cell of 8 takes partly written.
  test::Background bg({"enhance", db.string(), "--quiet", "--threads", "1", "--batch-clips", "5"}, dir.path / "int");
  wait_for_generated(db, 2, bg);
  bg.signal(SIGINT);
  CHECK(bg.wait() == 130);
  const int written = count_rows(db, "SELECT count(*) FROM clips WHERE origin = 'generated'");
  CHECK(written < 48);
  CHECK(count_rows(db, "SELECT count(*) FROM jobs WHERE status = 'interrupted'") == 1);
  // A cell the interrupted run finished (8 takes) is no longer planned, so its clips are
  // not "resumed": only those of partly written cells are (the interrupt may land on a
  // cell boundary).
  const int in_full_cells = 8 * count_rows(db, "SELECT count(*) FROM (SELECT 1 FROM clips WHERE origin = 'generated' "
                                                "GROUP BY action, style HAVING count(*) = 8)");
  const auto r = enhance_in_process(db, 2);
  CHECK(r.clips_resumed == written - in_full_cells);
  CHECK(count_rows(db, "SELECT count(*) FROM clips WHERE origin = 'generated'") == 48);
}

TEST_CASE("enhance (Bandai): plans and fills the 84 missing cells, deterministic, idempotent, resumable after SIGKILL early, mid-cell and late") {
  test::TempDir dir("enhance-bandai");
  const fs::path a = dir.path / "a.db";
  if (!import_bandai(a)) return;
  const fs::path b = dir.path / "b.db", k = dir.path / "k.db";
  fs::copy_file(a, b);
  fs::copy_file(a, k);
  const auto captured = hashes(a, corpus::Origin::captured);
  REQUIRE(captured.size() == 174);

  const auto ra = enhance_in_process(a, 2);
  CHECK(ra.cells_planned == 84);
  CHECK(ra.cells_unfillable == 0);
  CHECK(ra.cells_filled == 84);
  MESSAGE("Bandai fill: " << ra.clips_written << " clips, " << ra.frames_written << " frames in " << ra.seconds << " s");
  {
    auto c = corpus::Corpus::open(a.string(), corpus::OpenMode::read_only);
    auto cov = corpus::coverage(*c);
    REQUIRE(cov.ok());
    CHECK(cov->actions.size() == 16);
    CHECK(cov->missing.empty());
  }
  const auto captured_after = hashes(a, corpus::Origin::captured);
  CHECK(captured_after.size() == captured.size());
  CHECK(captured_after == captured);
  const auto generated = hashes(a, corpus::Origin::generated);
  CHECK(generated.size() == static_cast<std::size_t>(ra.clips_written));
  check_provenance(a);
  validate_provenance_schema(a, dir.path);
  CHECK(enhance_in_process(a, 2).clips_written == 0);

  enhance_in_process(b, 1);
  CHECK(hashes(b, corpus::Origin::generated) == generated);

  // SIGKILL early (from outside, once the job is recorded), mid-cell (inside the write
  // transaction of a cell's second clip, by the STYLEFILL_TEST_HOOK hook) and late
  // (after the last clip, before the job is closed); each rerun must end as `a` did.
  const auto reference_hashes = test::all_content_hashes(a);
  const auto reference_provenance = check_provenance(a);
  const auto order = test::sql_column(a, "SELECT action || '/' || style FROM clips WHERE origin = 'generated' ORDER BY id");
  REQUIRE(order.size() == generated.size());
  std::size_t mid = 0;  // clips committed before the mid-cell kill
  for (std::size_t i = 1; i < order.size() && mid == 0; ++i)
    if (order[i] == order[i - 1]) mid = i;
  REQUIRE(mid > 0);
  const std::string mid_cell = order[mid - 1];
  const auto in_cell = [&](const fs::path& db) {
    return count_rows(db, "SELECT count(*) FROM clips WHERE origin = 'generated' AND action || '/' || style = '" +
                              mid_cell + "'");
  };
  struct Kill {
    const char* name;
    std::vector<std::string> env;
  };
  const Kill kills[] = {{"early", {}},
                        // Rounds of one clip, so that a commit can fall inside a cell.
                        {"mid-cell", test::test_hook_env("kill-in-clip:" + std::to_string(mid))},
                        // The default rounds: the kill falls inside the commit of the round after clip `mid`'s.
                        {"mid-round", test::test_hook_env("kill-in-clip:" + std::to_string(mid))},
                        {"late", test::test_hook_env("kill-after-clip:" + std::to_string(generated.size()))}};
  for (const Kill& kill : kills) {
    const std::string kill_name = kill.name;
    CAPTURE(kill_name);
    const fs::path db = dir.path / (std::string(kill.name) + ".db");
    fs::copy_file(k, db);
    {
      std::vector<std::string> args = {"enhance", db.string(), "--quiet", "--threads", "2"};
      if (std::string(kill.name) == "mid-cell") args.insert(args.end(), {"--batch-clips", "1"});
      test::Background bg(args, dir.path / kill.name, {kill.env});
      if (kill.env.empty()) {
        wait_for_rows(db, "SELECT count(*) FROM jobs", 1, bg);
        bg.signal(SIGKILL);
      }
      CHECK(bg.wait() == 128 + SIGKILL);
    }
    test::check_corpus_consistent(db, /*settled=*/false);
    const int partial = count_rows(db, "SELECT count(*) FROM clips WHERE origin = 'generated'");
    MESSAGE("killed " << kill_name << " with " << partial << " of " << generated.size() << " clips written");
    CHECK(count_rows(db, "SELECT count(*) FROM jobs WHERE status = 'running'") == 1);
    if (std::string(kill.name) == "mid-cell") {
      CHECK(partial == static_cast<int>(mid));
      CHECK(in_cell(db) > 0);
      CHECK(in_cell(db) < in_cell(a));
    }
    if (std::string(kill.name) == "mid-round") {
      // Whole rounds only: the first round (of the first style group, at most 32 clips)
      // is durable, the one being committed is not.
      CHECK(partial > static_cast<int>(mid));
      CHECK(partial <= 32);
      CHECK(partial < static_cast<int>(generated.size()));
    }
    if (std::string(kill.name) == "late") CHECK(partial == static_cast<int>(generated.size()));
    test::Background rerun({"enhance", db.string(), "--quiet"}, dir.path / (std::string(kill.name) + "-rerun"));
    CHECK(rerun.wait() == 0);
    CHECK(hashes(db, corpus::Origin::generated) == generated);
    CHECK(test::all_content_hashes(db) == reference_hashes);
    test::check_corpus_consistent(db);
    CHECK(check_provenance(db) == reference_provenance);
    CHECK(count_rows(db, "SELECT count(*) FROM jobs WHERE status = 'interrupted'") == 1);
  }
}

TEST_CASE("enhance (procedural): a generated clip whose content is already stored stops the fill, keeps the round's clips before it, and marks the job failed") {
  test::TempDir dir("enhance-duplicate");
  const fs::path ref = dir.path / "ref.db", db = dir.path / "c.db";
  make_procedural_corpus(ref, 1);  // kick and march: 2 takes each
  fs::copy_file(ref, db);
  enhance_in_process(ref, 1);
  // The write order of the reference fill, and the content of its third clip.
  const auto order = test::sql_column(ref, "SELECT hash FROM clips WHERE origin = 'generated' ORDER BY id");
  REQUIRE(order.size() >= 4);
  const std::string victim = order[2];
  std::int64_t victim_id = 0;
  {
    corpus::Corpus r = open_rw(ref);
    corpus::ClipFilter f;
    f.origin = corpus::Origin::generated;
    const auto records = r.list_clips(f);
    REQUIRE(records.ok());
    for (const auto& rec : *records)
      if (rec.hash == victim) victim_id = rec.id;
  }
  REQUIRE(victim_id > 0);
  {
    // Plant that content in `db` as a generated clip of a full cell, where it changes
    // neither the library (captured clips only) nor the plan.
    corpus::Corpus r = open_rw(ref);
    auto anim = r.load_animation(victim_id);
    REQUIRE(anim.ok());
    corpus::Corpus c = open_rw(db);
    corpus::NewClip nc{&*anim, {"walk_neutral_planted", "walk", "neutral", "planted"}, corpus::Origin::generated, "", nlohmann::json::object(), {}};
    REQUIRE(c.insert_clip(nc).ok());
  }
  corpus::Corpus c = open_rw(db);
  enhance::EnhanceOptions o;
  o.threads = 1;
  const auto r = enhance::run_enhance(c, o);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == ErrorCode::conflict);
  CHECK(r.error().message.find("has the same content as") != std::string::npos);
  // The clips before it in its round were committed with it, whole; it and those after it were not.
  const auto written = test::sql_column(db, "SELECT hash FROM clips WHERE origin = 'generated' AND take != 'planted' ORDER BY id");
  CHECK(written == std::vector<std::string>(order.begin(), order.begin() + 2));
  CHECK(count_rows(db, "SELECT count(*) FROM jobs WHERE status = 'failed'") == 1);
  test::check_corpus_consistent(db);
}
