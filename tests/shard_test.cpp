// Sharded fills (enhance --shard K/N, merge): shards run one after another and merged
// give the single run's ids, takes, hashes and provenance for every N in 1..5; a merge
// refuses every kind of bad set and leaves the corpus byte-identical; a killed shard
// leaves no shard file and is simply run again; merging twice is a no-op.
#include <doctest/doctest.h>
#include <sqlite3.h>

#include "cli_support.hpp"
#include "db_support.hpp"
#include "enhance_support.hpp"
#include "stylefill/base/sha256.hpp"
#include "stylefill/enhance/merge.hpp"
#include "stylefill/enhance/run.hpp"
#include "stylefill/enhance/shard.hpp"

namespace {

corpus::Corpus open_corpus(const fs::path& db, corpus::OpenMode mode) {
  auto c = corpus::Corpus::open(db.string(), mode);
  REQUIRE_MESSAGE(c.ok(), c.error().to_string());
  return std::move(c).value();
}

enhance::EnhanceReport run_shard(const fs::path& db, int k, int n, const fs::path& out,
                                 const transfer::TransferSettings& settings = {}, bool regenerate = false) {
  corpus::Corpus c = open_corpus(db, corpus::OpenMode::read_only);
  enhance::EnhanceOptions o;
  o.threads = 2;
  o.settings = settings;
  o.filter.regenerate = regenerate;
  o.shard = enhance::ShardSpec{k, n};
  o.shard_output = out.string();
  auto r = enhance::run_enhance(c, o);
  REQUIRE_MESSAGE(r.ok(), r.error().to_string());
  return std::move(r).value();
}

std::vector<std::string> run_shards(const fs::path& db, int n, const fs::path& dir, bool regenerate = false) {
  std::vector<std::string> files;
  for (int k = 1; k <= n; ++k) {
    files.push_back((dir / ("shard-" + std::to_string(k) + "-of-" + std::to_string(n) + ".db")).string());
    run_shard(db, k, n, files.back(), {}, regenerate);
  }
  return files;
}

Result<enhance::MergeReport> merge(const fs::path& db, const std::vector<std::string>& shards) {
  corpus::Corpus c = open_corpus(db, corpus::OpenMode::read_write);
  return enhance::merge_shards(c, shards);
}

void single_run(const fs::path& db, bool regenerate = false) {
  corpus::Corpus c = open_corpus(db, corpus::OpenMode::read_write);
  enhance::EnhanceOptions o;
  o.threads = 2;
  o.filter.regenerate = regenerate;
  auto r = enhance::run_enhance(c, o);
  REQUIRE_MESSAGE(r.ok(), r.error().to_string());
}

// The corpus file and its WAL, byte for byte (a refused merge must not touch either).
std::string file_bytes(const fs::path& db) {
  return sha256_hex(test::slurp(db)) + " " + sha256_hex(test::slurp(db.string() + "-wal"));
}

// Flips one bit in the middle of the frames of the shard's first clip (sqlite3 blob I/O).
void flip_frame_byte(const fs::path& shard) {
  const auto seq = test::sql_column(shard, "SELECT seq FROM clips ORDER BY seq LIMIT 1");
  REQUIRE(seq.size() == 1);
  sqlite3* h = nullptr;
  REQUIRE(sqlite3_open(shard.c_str(), &h) == SQLITE_OK);
  sqlite3_blob* blob = nullptr;
  REQUIRE(sqlite3_blob_open(h, "main", "clips", "frames", std::stoll(seq.front()), 1, &blob) == SQLITE_OK);
  const int at = sqlite3_blob_bytes(blob) / 2;
  unsigned char byte = 0;
  REQUIRE(sqlite3_blob_read(blob, &byte, 1, at) == SQLITE_OK);
  byte ^= 1;
  REQUIRE(sqlite3_blob_write(blob, &byte, 1, at) == SQLITE_OK);
  sqlite3_blob_close(blob);
  sqlite3_close(h);
}

}  // namespace

TEST_CASE("shard: K/N parsing and the partition by expected frames") {
  CHECK(enhance::parse_shard_spec("3/4").ok());
  CHECK(enhance::parse_shard_spec("1/1")->count == 1);
  for (const char* bad : {"0/4", "5/4", "4", "/4", "1/", "a/4", "1/4x", "-1/4", "1/1001", ""}) {
    CAPTURE(bad);
    const auto r = enhance::parse_shard_spec(bad);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::usage);
  }
  // One cell of 50 long clips against many short cells: frames decide, not counts.
  enhance::Plan plan;
  auto cell = [&](const std::string& action, long long frames) {
    enhance::PlanCell c;
    c.action = action;
    c.style = "angry";
    c.expected_frames = frames;
    plan.cells.push_back(c);
  };
  cell("big", 50 * 900);
  for (int i = 0; i < 9; ++i) cell("small" + std::to_string(i), 5000);
  cell("done", 0);
  const auto shard = enhance::assign_shards(plan, 2);
  CHECK(shard[0] == 1);  // the largest first, alone on shard 1
  for (int i = 1; i <= 9; ++i) CHECK(shard[static_cast<std::size_t>(i)] == 2);
  CHECK(shard[10] == 0);  // nothing to do: no shard
  CHECK(enhance::assign_shards(plan, 2) == shard);  // a pure function
  const auto three = enhance::assign_shards(plan, 3);
  long long load[4] = {0, 0, 0, 0};
  for (std::size_t i = 0; i < plan.cells.size(); ++i) load[three[i]] += plan.cells[i].expected_frames;
  CHECK(load[1] == 45000);
  CHECK(load[2] == 25000);
  CHECK(load[3] == 20000);
}

TEST_CASE("shard (procedural): N = 1..5 shards run one after another and merged give the single run's bytes, a second merge is a no-op") {
  test::TempDir dir("shard-n");
  const fs::path base = dir.path / "base.db", single = dir.path / "single.db";
  make_procedural_corpus(base, 2);
  fs::copy_file(base, single);
  single_run(single);
  const auto want = fill_fingerprint(single);
  REQUIRE(test::sql_count(single, "SELECT count(*) FROM clips WHERE origin = 'generated'") >= 10);
  for (int n = 1; n <= 5; ++n) {
    CAPTURE(n);
    const fs::path db = dir.path / ("n" + std::to_string(n) + ".db");
    const fs::path sd = dir.path / ("shards-" + std::to_string(n));
    fs::create_directories(sd);
    fs::copy_file(base, db);
    const std::string before = file_bytes(db);
    const auto files = run_shards(db, n, sd);
    CHECK(file_bytes(db) == before);  // a shard never writes the corpus
    int items = 0;
    for (const auto& f : files) items += static_cast<int>(test::sql_count(f, "SELECT count(*) FROM clips"));
    auto m = merge(db, files);
    REQUIRE_MESSAGE(m.ok(), m.error().to_string());
    CHECK_FALSE(m->already_merged);
    CHECK(m->clips_written == items);
    CHECK(fill_fingerprint(db) == want);
    test::check_corpus_consistent(db);
    CHECK(test::sql_count(db, "SELECT count(*) FROM jobs WHERE status = 'done' AND json_extract(config, '$.shards') = " +
                                  std::to_string(n)) == 1);
    // Every provenance names the merge's job.
    CHECK(test::sql_count(db, "SELECT count(*) FROM provenance p JOIN clips c ON c.id = p.clip_id "
                              "WHERE json_extract(p.document, '$.volatile.job_id') IS NOT c.job_id") == 0);
    const std::string merged = file_bytes(db);
    auto again = merge(db, files);
    REQUIRE_MESSAGE(again.ok(), again.error().to_string());
    CHECK(again->already_merged);
    CHECK(file_bytes(db) == merged);
  }
}

TEST_CASE("shard (procedural): --regenerate through shards replaces the generated clips as a single run does") {
  test::TempDir dir("shard-regen");
  const fs::path a = dir.path / "a.db", b = dir.path / "b.db";
  make_procedural_corpus(a, 1);
  single_run(a);
  fs::copy_file(a, b);
  single_run(a, true);
  const auto files = run_shards(b, 3, dir.path, true);
  // The shards planned to replace b's generated clips; a corpus changed meanwhile (one
  // more clip) refuses them, though every clip they hold may equal one stored.
  const fs::path changed = dir.path / "changed.db";
  fs::copy_file(b, changed);
  {
    auto c = open_corpus(changed, corpus::OpenMode::read_write);
    const auto extra = motion::procedural_action("wave", 2.0, 30, 77);
    corpus::NewClip nc{&*extra, {"wave_neutral_077", "wave", "neutral", "077"}, corpus::Origin::captured, "", {}, {}};
    REQUIRE(c.insert_clip(nc).ok());
  }
  auto refused = merge(changed, files);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().to_string().find("before it changed") != std::string::npos);
  auto m = merge(b, files);
  REQUIRE_MESSAGE(m.ok(), m.error().to_string());
  CHECK(m->clips_replaced > 0);
  CHECK(fill_fingerprint(b) == fill_fingerprint(a));
  // Merged once, then the corpus changes: the same set again is still a no-op.
  {
    auto c = open_corpus(b, corpus::OpenMode::read_write);
    const auto extra = motion::procedural_action("wave", 2.0, 30, 78);
    corpus::NewClip nc{&*extra, {"wave_neutral_078", "wave", "neutral", "078"}, corpus::Origin::captured, "", {}, {}};
    REQUIRE(c.insert_clip(nc).ok());
  }
  const std::string before = file_bytes(b);
  auto again = merge(b, files);
  REQUIRE_MESSAGE(again.ok(), again.error().to_string());
  CHECK(again->already_merged);
  CHECK(file_bytes(b) == before);
}

TEST_CASE("shard (procedural): a merge refuses a bad set, names the shard and the reason, and leaves the corpus byte-identical") {
  test::TempDir dir("shard-refuse");
  const fs::path db = dir.path / "c.db", other = dir.path / "other.db";
  make_procedural_corpus(db, 2);
  make_procedural_corpus(other, 3);  // another corpus: one more neutral take per action
  const auto files = run_shards(db, 3, dir.path);
  const std::string before = file_bytes(db);
  struct Case {
    std::string name;
    std::vector<std::string> shards;
    std::string says;
  };
  std::vector<Case> cases;
  cases.push_back({"missing shard", {files[0], files[2]}, "shard 2/3 missing"});
  cases.push_back({"duplicate shard", {files[0], files[1], files[1], files[2]}, "given twice"});
  {
    const fs::path o = dir.path / "other-1.db";
    run_shard(other, 1, 3, o);
    cases.push_back({"shard of another corpus", {o.string(), files[1], files[2]}, "planned on another corpus"});
  }
  // A copy of shard `k` (0-based) changed by `sql`, in the set in place of the original.
  auto edited = [&](std::size_t k, const std::string& name, const std::string& sql) {
    const fs::path s = dir.path / name;
    fs::copy_file(files[k], s);
    if (!sql.empty()) test::exec_sql(s, sql);
    std::vector<std::string> set = files;
    set[k] = s.string();
    return set;
  };
  cases.push_back({"shard of another tool commit",
                   edited(1, "commit-2.db", "UPDATE header SET value = 'abc1234' WHERE key = 'git_commit'"),
                   "rerun it with this build"});
  {
    const fs::path s = dir.path / "settings-3.db";
    transfer::TransferSettings changed;
    changed.blend_width = 1.0;
    run_shard(db, 3, 3, s, changed);
    cases.push_back({"shard of other settings", {files[0], files[1], s.string()}, "transfer settings"});
  }
  {
    auto set = edited(0, "flipped-1.db", "");
    flip_frame_byte(set[0]);
    cases.push_back({"flipped byte in a clip", set, "does not match its content hash"});
  }
  cases.push_back({"shard without one of its clips",
                   edited(1, "short-2.db", "DELETE FROM clips WHERE seq = (SELECT max(seq) FROM clips)"),
                   "has no clip for item"});
  cases.push_back({"shard whose items were edited",
                   edited(1, "items-2.db", "UPDATE items SET shard = 1 WHERE seq = (SELECT min(seq) FROM clips)"),
                   "plan digest"});
  cases.push_back({"shard holding another shard's clip",
                   edited(1, "foreign-2.db",
                          "ATTACH " + test::shell_quote(files[0]) + " AS o; INSERT INTO clips SELECT * FROM o.clips LIMIT 1"),
                   "which is not one of its items"});
  const std::string first_clip = " WHERE seq = (SELECT min(seq) FROM clips)";
  cases.push_back({"clip with another take",
                   edited(0, "take-1.db", "UPDATE clips SET take = 'x999'" + first_clip), "is labelled"});
  cases.push_back({"clip whose provenance names another input",
                   edited(0, "prov-1.db",
                          "UPDATE clips SET provenance = json_set(provenance, '$.wasDerivedFrom.id', 99999)" + first_clip),
                   "has provenance that does not name"});
  cases.push_back({"clip whose provenance has the wrong types",
                   edited(0, "types-1.db", "UPDATE clips SET provenance = json_set(provenance, '$.volatile', 5)" + first_clip),
                   "has provenance that does not name"});
  cases.push_back({"shard whose items name a shard out of range",
                   edited(1, "range-2.db", "UPDATE items SET shard = 7 WHERE seq = 0"), "belongs to shard 7 of 3"});
  cases.push_back({"shard whose index has trailing text",
                   edited(1, "suffix-2.db", "UPDATE header SET value = value || 'x' WHERE key = 'shard_index'"),
                   "not a whole number"});
  cases.push_back({"shard whose items are numbered past int",
                   edited(1, "wrap-2.db", "UPDATE items SET seq = seq + 4294967296"), "are not numbered 0, 1"});
  cases.push_back({"shard whose clips table lost its types",
                   edited(1, "untyped-2.db",
                          "CREATE TABLE c2 AS SELECT * FROM clips; DROP TABLE clips; ALTER TABLE c2 RENAME TO clips"),
                   "tables are not those of schemas/shard.sql"});
  {
    const fs::path s = dir.path / "not-a-shard.db";
    fs::copy_file(other, s);
    cases.push_back({"a corpus given as a shard", {files[0], files[1], s.string()}, "not a usable shard"});
  }
  for (const Case& c : cases) {
    CAPTURE(c.name);
    auto m = merge(db, c.shards);
    REQUIRE_FALSE(m.ok());
    CHECK_MESSAGE(m.error().to_string().find(c.says) != std::string::npos, m.error().to_string());
    const std::string said = m.error().to_string();
    const bool says_nothing_merged =
        said.find("nothing was merged") != std::string::npos || said.find("not a usable shard") != std::string::npos;
    CHECK(says_nothing_merged);
    CHECK(file_bytes(db) == before);
  }
  // The corpus changed after the shards were planned (one more clip imported).
  {
    const fs::path changed = dir.path / "changed.db";
    fs::copy_file(db, changed);
    auto c = open_corpus(changed, corpus::OpenMode::read_write);
    const auto extra = motion::procedural_action("walk", 2.0, 30, 99);
    corpus::NewClip nc{&*extra, {"walk_neutral_099", "walk", "neutral", "099"}, corpus::Origin::captured, "", {}, {}};
    REQUIRE(c.insert_clip(nc).ok());
    const std::string changed_before = file_bytes(changed);
    auto m = merge(changed, files);
    REQUIRE_FALSE(m.ok());
    CHECK(m.error().to_string().find("before it changed") != std::string::npos);
    CHECK(file_bytes(changed) == changed_before);
  }
  // The good set still merges.
  auto m = merge(db, files);
  REQUIRE_MESSAGE(m.ok(), m.error().to_string());
  test::check_corpus_consistent(db);
}

TEST_CASE("shard (procedural, CLI): a shard SIGKILLed mid-run leaves no shard file, its rerun merges to the single run's bytes") {
  test::TempDir dir("shard-kill");
  const fs::path db = dir.path / "c.db", single = dir.path / "single.db";
  make_procedural_corpus(db, 3);
  fs::copy_file(db, single);
  single_run(single);
  std::vector<std::string> files;
  for (int k = 1; k <= 2; ++k) files.push_back((dir.path / ("s" + std::to_string(k) + ".db")).string());
  auto env = test::test_hook_env("kill-after-clip:2");
  env.push_back("STYLEFILL_TEST_HOOK_SHARD=2");
  for (int k = 1; k <= 2; ++k) {
    const auto r = test::run_cli({"enhance", db.string(), "--shard", std::to_string(k) + "/2", "--output", files[k - 1],
                                  "--quiet"},
                                 dir.path / ("run" + std::to_string(k)), {env});
    CHECK_MESSAGE(r.code == (k == 2 ? 128 + SIGKILL : 0), r.err);
  }
  CHECK(fs::exists(files[0]));
  CHECK_FALSE(fs::exists(files[1]));  // only its temporary file is left
  auto m = merge(db, files);
  REQUIRE_FALSE(m.ok());
  CHECK(m.error().to_string().find("no shard file") != std::string::npos);
  const auto rerun = test::run_cli({"enhance", db.string(), "--shard", "2/2", "--output", files[1], "--quiet"},
                                   dir.path / "rerun");
  REQUIRE_MESSAGE(rerun.code == 0, rerun.err);
  const auto merged = test::run_cli({"merge", db.string(), files[0], files[1]}, dir.path / "merge");
  REQUIRE_MESSAGE(merged.code == 0, merged.err);
  CHECK(fill_fingerprint(db) == fill_fingerprint(single));
  // Usage errors of the CLI: --shard without --output, --output without --shard.
  CHECK(test::run_cli({"enhance", db.string(), "--shard", "1/2"}, dir.path / "u1").code == 2);
  CHECK(test::run_cli({"enhance", db.string(), "--output", files[0]}, dir.path / "u2").code == 2);
  CHECK(test::run_cli({"enhance", db.string(), "--shard", "3/2", "--output", files[0]}, dir.path / "u3").code == 2);
  // An existing file that is not a shard is never replaced.
  const auto clobber = test::run_cli({"enhance", db.string(), "--shard", "1/2", "--output", single.string()},
                                     dir.path / "u4");
  CHECK(clobber.code == 1);
  CHECK(clobber.err.find("not a stylefill shard file") != std::string::npos);
}

TEST_CASE("shard (Bandai, CLI): 4 shards and a merge give the single run's ids, takes, hashes and provenance") {
  test::TempDir dir("shard-bandai");
  const fs::path db = dir.path / "c.db", single = dir.path / "single.db";
  if (!import_bandai(db)) return;
  fs::copy_file(db, single);
  const auto one = test::run_cli({"enhance", single.string(), "--threads", "2", "--quiet"}, dir.path / "single");
  REQUIRE_MESSAGE(one.code == 0, one.err);
  std::vector<std::string> files;
  for (int k = 1; k <= 4; ++k) {
    files.push_back((dir.path / ("s" + std::to_string(k) + ".db")).string());
    const auto r = test::run_cli({"enhance", db.string(), "--shard", std::to_string(k) + "/4", "--output", files.back(),
                                  "--threads", "2", "--quiet"},
                                 dir.path / ("shard" + std::to_string(k)));
    REQUIRE_MESSAGE(r.code == 0, r.err);
    // Balanced by frames: each shard holds a quarter of the 57,190 frames, give or take a cell.
    const long long frames = test::sql_count(files.back(), "SELECT sum(frame_count) FROM clips");
    CHECK(frames > 57190 / 4 - 2000);
    CHECK(frames < 57190 / 4 + 2000);
  }
  std::vector<std::string> args{"merge", db.string()};
  args.insert(args.end(), files.begin(), files.end());
  const auto m = test::run_cli(args, dir.path / "merge");
  REQUIRE_MESSAGE(m.code == 0, m.err);
  CHECK(m.out.find("wrote 126 clips") != std::string::npos);
  CHECK(fill_fingerprint(db) == fill_fingerprint(single));
  test::check_corpus_consistent(db);
}
