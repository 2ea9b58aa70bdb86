// Several stylefill processes on one corpus: writers (enhance, import) take the
// corpus lock and refuse with a message naming the holder; readers (export,
// coverage) read a consistent snapshot while a writer commits. Whatever the
// interleaving, the corpus ends consistent and equal to one written alone.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>
#include <set>

#include "cli_support.hpp"
#include "corpus_support.hpp"
#include "db_support.hpp"

using namespace stylefill;
namespace fs = std::filesystem;

namespace {

// The hashes an enhance alone ends with, on a copy of `db`.
std::vector<std::string> enhanced_alone(const fs::path& db, const fs::path& dir) {
  const fs::path copy = dir / "alone.db";
  fs::copy_file(db, copy);
  const test::CliRun r = test::run_cli({"enhance", copy.string(), "--quiet"}, dir / "alone");
  REQUIRE_MESSAGE(r.code == 0, r.err);
  return test::all_content_hashes(copy);
}

std::string lock_message(const fs::path& db, const std::string& command, pid_t pid) {
  return "another stylefill " + command + " is running on this corpus (pid " + std::to_string(pid) + ", holding " +
         db.string() + ".lock); wait for it to finish";
}

}  // namespace

TEST_CASE("concurrency: while an enhance holds the corpus, a second enhance and an import are refused by name, an export reads a snapshot, and the run then completes") {
  test::TempDir dir("conc-paused");
  const fs::path db = test::synth_corpus(dir.path);
  const fs::path extra = test::extra_clip(dir.path);
  const auto expected = enhanced_alone(db, dir.path);
  REQUIRE(expected.size() == 16);

  // The run pauses itself after its first clip: lock held, job running, 1 of 3 written
  // (its three cells are of three styles, so each round holds one clip).
  test::Background first({"enhance", db.string(), "--quiet"}, dir.path / "first", {test::test_hook_env("stop-after-clip:1")});
  REQUIRE(first.wait_stopped());
  const std::string before = test::slurp(db);
  CHECK(test::sql_count(db, "SELECT count(*) FROM clips") == 14);

  const test::CliRun second = test::run_cli({"enhance", db.string(), "--quiet"}, dir.path / "second");
  CHECK(second.code == 1);
  CHECK(second.err == "stylefill: " + db.string() + ": " + lock_message(db, "enhance", first.pid()) + "\n");
  const test::CliRun imp = test::run_cli(test::synth_import_args(db, extra), dir.path / "import");
  CHECK(imp.code == 1);
  CHECK(imp.err.find(lock_message(db, "enhance", first.pid())) != std::string::npos);
  CHECK(imp.out.empty());  // refused before it looked at a file
  CHECK(test::sql_count(db, "SELECT count(*) FROM clips") == 14);
  CHECK(test::sql_count(db, "SELECT count(*) FROM jobs") == 1);

  // Readers are not locked out; they see the committed clips.
  const test::CliRun ex = test::run_cli({"export", db.string(), (dir.path / "out").string()}, dir.path / "export");
  REQUIRE_MESSAGE(ex.code == 0, ex.err);
  const auto manifest = nlohmann::json::parse(test::slurp(dir.path / "out" / "manifest.json"));
  CHECK(manifest["clip_count"] == 14);
  for (const auto& c : manifest["clips"]) CHECK(fs::is_regular_file(dir.path / "out" / c["path"].get<std::string>()));
  const test::CliRun cov = test::run_cli({"coverage", db.string(), "--json"}, dir.path / "coverage");
  CHECK(cov.code == 0);
  // A dry run writes nothing, so it takes no writer lock either: it runs beside the writer.
  const test::CliRun dry = test::run_cli({"enhance", db.string(), "--dry-run", "--quiet"}, dir.path / "dry");
  CHECK_MESSAGE(dry.code == 0, dry.err);
  CHECK_MESSAGE(dry.out.rfind("dry run: ", 0) == 0, dry.out);
  CHECK(test::slurp(db) == before);  // none of them wrote

  first.resume();
  CHECK(first.wait() == 0);
  test::check_corpus_consistent(db);
  CHECK(test::all_content_hashes(db) == expected);
  CHECK(test::sql_count(db, "SELECT count(*) FROM jobs WHERE status = 'done'") == 1);
  // With the lock free the import goes in; the enhance result is untouched by it.
  const test::CliRun later = test::run_cli(test::synth_import_args(db, extra), dir.path / "later");
  CHECK(later.code == 0);
  CHECK(later.out == "imported 1, skipped 0 (already present), rejected 0\n");
  CHECK(test::sql_count(db, "SELECT count(*) FROM clips") == 17);
  test::check_corpus_consistent(db);
}

TEST_CASE("concurrency: enhance, import and export racing on one corpus never corrupt it, duplicate a clip or change the result") {
  test::TempDir dir("conc-race");
  const fs::path base = test::synth_corpus(dir.path, "base.db");
  const fs::path extra = test::extra_clip(dir.path);
  // The lock serializes the writers, so the corpus ends as import-then-enhance or as
  // enhance-then-import, never as a mix.
  const auto serial = [&](bool import_first) {
    const fs::path db = dir.path / (import_first ? "import-first.db" : "enhance-first.db");
    fs::copy_file(base, db);
    const std::vector<std::string> enhance = {"enhance", db.string(), "--quiet"};
    const auto first = import_first ? test::synth_import_args(db, extra) : enhance;
    const auto second = import_first ? enhance : test::synth_import_args(db, extra);
    REQUIRE(test::run_cli(first, dir.path / "serial").code == 0);
    REQUIRE(test::run_cli(second, dir.path / "serial").code == 0);
    return test::all_content_hashes(db);
  };
  const auto enhance_first = serial(false), import_first = serial(true);
  REQUIRE(enhance_first.size() == 17);
  REQUIRE(import_first.size() == 17);
  REQUIRE(enhance_first != import_first);
  std::set<std::string> any_state(enhance_first.begin(), enhance_first.end());
  any_state.insert(import_first.begin(), import_first.end());

  for (int round = 0; round < 3; ++round) {
    CAPTURE(round);
    const fs::path db = dir.path / ("r" + std::to_string(round) + ".db");
    fs::copy_file(base, db);
    const std::string tag = "r" + std::to_string(round);
    // Started together, in a different order each round.
    std::vector<std::unique_ptr<test::Background>> runs(3);
    const std::vector<std::string> enhance = {"enhance", db.string(), "--quiet"};
    const std::vector<std::string> exp = {"export", db.string(), (dir.path / (tag + "-out")).string()};
    const int order[3][3] = {{0, 1, 2}, {1, 0, 2}, {2, 1, 0}};
    for (int k : order[round]) {
      const std::vector<std::string>& args = k == 0 ? enhance : k == 1 ? test::synth_import_args(db, extra) : exp;
      runs[k] = std::make_unique<test::Background>(args, dir.path / (tag + "-" + std::to_string(k)));
    }
    int codes[3];
    for (int k = 0; k < 3; ++k) codes[k] = runs[k]->wait_or_kill(std::chrono::seconds(120));
    const std::string enhance_err = test::slurp(dir.path / (tag + "-0.err"));
    const std::string import_err = test::slurp(dir.path / (tag + "-1.err"));
    // A writer either ran or was refused by the lock; the reader always succeeds.
    CHECK((codes[0] == 0 || (codes[0] == 1 && enhance_err.find("is running on this corpus") != std::string::npos)));
    CHECK((codes[1] == 0 || (codes[1] == 1 && import_err.find("is running on this corpus") != std::string::npos)));
    CHECK_MESSAGE(codes[2] == 0, test::slurp(dir.path / (tag + "-2.err")));
    CHECK(codes[0] + codes[1] <= 1);  // they cannot both be refused
    test::check_corpus_consistent(db);
    // What the export saw was one state of the corpus: clips of either serial order,
    // each whole.
    const auto manifest = nlohmann::json::parse(test::slurp(dir.path / (tag + "-out") / "manifest.json"));
    CHECK(manifest["clip_count"].get<int>() >= 13);
    for (const auto& c : manifest["clips"]) {
      CHECK(any_state.count(c["content_hash"].get<std::string>()) == 1);
      CHECK(fs::is_regular_file(dir.path / (tag + "-out") / c["path"].get<std::string>()));
    }
    // Finish what a refused writer did not do; the end state is the same every round.
    if (codes[0] != 0) CHECK(test::run_cli(enhance, dir.path / (tag + "-again")).code == 0);
    if (codes[1] != 0) CHECK(test::run_cli(test::synth_import_args(db, extra), dir.path / (tag + "-again")).code == 0);
    const auto end = test::all_content_hashes(db);
    CHECK((end == enhance_first || end == import_first));
    test::check_corpus_consistent(db);
  }
}

TEST_CASE("concurrency: a lock file that is a symbolic link is refused, and its target is not touched") {
  test::TempDir dir("conc-locklink");
  const fs::path db = test::synth_corpus(dir.path);
  fs::remove(dir.path / "c.db.lock");
  const fs::path victim = dir.path / "victim.txt";
  test::write_text(victim, "precious\n");
  fs::create_symlink(victim, dir.path / "c.db.lock");
  for (const auto& args : {std::vector<std::string>{"enhance", db.string(), "--quiet"},
                           std::vector<std::string>{"import", db.string(), (dir.path / "bvh").string(), "--name-template",
                                                    "{action}_{style}_{take}.bvh"}}) {
    CAPTURE(args[0]);
    const test::CliRun r = test::run_cli(args, dir.path / "run");
    CHECK(r.code == 1);
    CHECK(r.err.find(db.string() + ".lock: lock file is a symbolic link") != std::string::npos);
  }
  CHECK(test::slurp(victim) == "precious\n");
  CHECK(test::sql_count(db, "SELECT count(*) FROM clips WHERE origin = 'generated'") == 0);
}
