// The SQLite corpus: the canonical encoding, opening and refusing files, inserts and
// their conflicts, loading, and coverage. Import and export: corpus_import_test.cpp.
#include <doctest/doctest.h>
#include <sqlite3.h>

#include <bit>
#include <cmath>
#include <set>

#include "corpus_support.hpp"
#include "db_support.hpp"
#include "enhance_support.hpp"
#include "stylefill/base/sha256.hpp"
#include "stylefill/corpus/corpus.hpp"
#include "stylefill/corpus/coverage.hpp"
#include "stylefill/corpus/encoding.hpp"
#include "stylefill/corpus/schema.hpp"

using namespace stylefill;
using namespace stylefill::corpus;
namespace fs = std::filesystem;

namespace {

Corpus open_ok(const fs::path& p, OpenMode mode = OpenMode::create) {
  auto c = Corpus::open(p.string(), mode);
  REQUIRE_MESSAGE(c.ok(), c.error().to_string());
  return std::move(c).value();
}

Error open_error(const fs::path& p, OpenMode mode) {
  auto c = Corpus::open(p.string(), mode);
  REQUIRE(!c.ok());
  return c.error();
}

NewClip clip_of(const motion::Animation& a, std::string action, std::string style, std::string take,
                std::string name = {}) {
  NewClip c;
  c.animation = &a;
  c.labels = {name.empty() ? action + "_" + style + "_" + take : name, action, style, take};
  return c;
}

InsertOutcome insert_ok(Corpus& c, const NewClip& clip) {
  auto r = c.insert_clip(clip);
  REQUIRE_MESSAGE(r.ok(), r.error().to_string());
  return *r;
}

// DIR/c.db holding clip 1: the tiny animation as walk/happy/1.
fs::path corpus_with_one_clip(const test::TempDir& dir) {
  const fs::path p = dir.path / "c.db";
  const motion::Animation a = test::tiny_animation();
  Corpus c = open_ok(p);
  insert_ok(c, clip_of(a, "walk", "happy", "1"));
  return p;
}

}  // namespace

TEST_CASE("corpus encoding: the frames blob is little-endian binary64 in [frame][channel] order") {
  motion::Animation a = test::tiny_animation(2);
  a.values[0] = 1.0;                        // channel 0, frame 0
  a.values[1] = -2.5;                       // channel 0, frame 1
  a.values[2] = std::nextafter(3.0, 4.0);   // channel 1, frame 0
  const auto blob = encode_frames(a);
  REQUIRE(blob.size() == 2 * 9 * 8);
  const std::vector<unsigned char> one = {0, 0, 0, 0, 0, 0, 0xF0, 0x3F};  // 1.0
  CHECK(std::vector<unsigned char>(blob.begin(), blob.begin() + 8) == one);
  // Row-major: the second value of the blob is channel 1 of frame 0; frame 1 starts at 9 * 8.
  std::uint64_t second = 0, tenth = 0;
  for (int i = 0; i < 8; ++i) second |= std::uint64_t{blob[8 + i]} << (8 * i);
  for (int i = 0; i < 8; ++i) tenth |= std::uint64_t{blob[72 + i]} << (8 * i);
  CHECK(std::bit_cast<double>(second) == std::nextafter(3.0, 4.0));
  CHECK(std::bit_cast<double>(tenth) == -2.5);
  std::vector<double> back;
  REQUIRE(decode_frames(blob, 2, 9, back, "t").ok());
  CHECK(back == a.values);
  // A blob of the wrong size is refused, naming the clip.
  const Status short_blob = decode_frames(std::span(blob).first(blob.size() - 1), 2, 9, back, "clip 7");
  REQUIRE(!short_blob.ok());
  CHECK(short_blob.error().file == "clip 7");
  CHECK(!decode_frames(blob, 3, 9, back, "t").ok());
}

TEST_CASE("corpus encoding: content hash follows the documented bytes and sees one changed value") {
  const motion::Animation a = test::tiny_animation(3, 0.5);
  const std::string h = content_hash(a);
  CHECK(h.size() == 64);
  CHECK(content_hash(test::tiny_animation(3, 0.5)) == h);  // deterministic
  const auto blob = encode_frames(a);
  const std::string expect_bytes = "stylefill-clip-v1\n" + skeleton_hash(*a.skeleton) + "\n0.05\n3\n9\n" +
                                   std::string(blob.begin(), blob.end());
  CHECK(h == sha256_hex(expect_bytes));
  CHECK(skeleton_hash(*a.skeleton) == sha256_hex(skeleton_text(*a.skeleton)));
  CHECK(skeleton_text(*a.skeleton).starts_with("HIERARCHY\nROOT Hips\n"));

  motion::Animation b = a;
  b.values[13] = std::nextafter(b.values[13], 1e9);  // one ulp in one value
  CHECK(content_hash(b) != h);
  motion::Animation c = a;
  c.frame_time = 1.0 / 30;
  CHECK(content_hash(c) != h);
  const motion::Animation d = test::tiny_animation(3, 0.5, 11.0);  // other bone length
  CHECK(skeleton_hash(*d.skeleton) != skeleton_hash(*a.skeleton));
  CHECK(content_hash(d) != h);
}

TEST_CASE("corpus schema: a new file gets the newest version, WAL, the format mark, and reopens in every mode") {
  test::TempDir dir("schema-new");
  const fs::path p = dir.path / "c.db";
  CHECK(migrations().size() == static_cast<std::size_t>(kSchemaVersion));
  for (std::size_t i = 0; i < migrations().size(); ++i) CHECK(migrations()[i].from == static_cast<int>(i));
  {
    Corpus c = open_ok(p);
    auto state = inspect_schema(c.database());
    REQUIRE(state.ok());
    CHECK(state->version == kSchemaVersion);
    CHECK(state->version == 3);
    auto page = c.database().prepare("PRAGMA page_size");
    REQUIRE(page.ok());
    REQUIRE(page->step_row().ok());
    CHECK(page->column_int(0) == 65536);  // a new corpus's pages (Corpus::open)
    CHECK(state->ours);
    CHECK(*c.meta("format") == std::optional<std::string>("stylefill-corpus"));
    CHECK(!c.neutral_style()->has_value());
    CHECK(*c.clip_count() == 0);
    auto mode = c.database().prepare("PRAGMA journal_mode");
    REQUIRE(mode.ok());
    REQUIRE(mode->step_row().ok());
    CHECK(mode->column_text(0) == "wal");
    auto fk = c.database().prepare("PRAGMA foreign_keys");
    REQUIRE(fk.ok());
    REQUIRE(fk->step_row().ok());
    CHECK(fk->column_int(0) == 1);
  }
  CHECK(open_ok(p, OpenMode::read_write).mode() == OpenMode::read_write);
  CHECK(open_ok(p, OpenMode::read_only).mode() == OpenMode::read_only);
  CHECK(open_ok(p, OpenMode::create).clip_count().ok());
}

TEST_CASE("corpus schema: missing, newer, foreign, empty and garbage files are refused by name") {
  test::TempDir dir("schema-refuse");
  // Missing: an error for read_only/read_write, and the file is not created.
  const fs::path missing = dir.path / "missing.db";
  for (OpenMode m : {OpenMode::read_only, OpenMode::read_write}) {
    const Error e = open_error(missing, m);
    CHECK(e.code == ErrorCode::not_found);
    CHECK(e.file == missing.string());
    CHECK(!fs::exists(missing));
  }
  // Newer schema version.
  const fs::path newer = dir.path / "newer.db";
  { open_ok(newer); }
  test::exec_sql(newer, "PRAGMA user_version = 4");
  for (OpenMode m : {OpenMode::read_only, OpenMode::read_write, OpenMode::create}) {
    const Error e = open_error(newer, m);
    CHECK(e.to_string() == newer.string() + ": written by a newer stylefill: schema version 4, this build knows up to 3");
  }
  // Another program's SQLite database, with and without a user_version.
  const fs::path foreign = dir.path / "foreign.db";
  test::exec_sql(foreign, "CREATE TABLE songs (title TEXT); INSERT INTO songs VALUES ('x')");
  const std::string foreign_bytes = test::slurp(foreign);
  for (OpenMode m : {OpenMode::read_only, OpenMode::read_write, OpenMode::create}) {
    const Error e = open_error(foreign, m);
    CHECK(e.file == foreign.string());
    CHECK(e.message.find("not a stylefill corpus: a SQLite database of another program") == 0);
  }
  CHECK(test::slurp(foreign) == foreign_bytes);  // refused without touching it
  test::exec_sql(foreign, "PRAGMA user_version = 1");
  CHECK(open_error(foreign, OpenMode::read_write).message.find("another program") != std::string::npos);
  // Tables of ours but no format mark.
  const fs::path unmarked = dir.path / "unmarked.db";
  { open_ok(unmarked); }
  test::exec_sql(unmarked, "DELETE FROM meta WHERE key = 'format'");
  CHECK(open_error(unmarked, OpenMode::read_only).message.find("not a stylefill corpus") == 0);
  // Garbage and an empty file.
  const fs::path garbage = dir.path / "garbage.db";
  test::write_text(garbage, std::string(4096, 'x') + "this is not sqlite");
  for (OpenMode m : {OpenMode::read_only, OpenMode::read_write, OpenMode::create}) {
    const Error e = open_error(garbage, m);
    CHECK(e.to_string() == garbage.string() + ": not a stylefill corpus: file is not a database");
  }
  CHECK(test::slurp(garbage) == std::string(4096, 'x') + "this is not sqlite");
  const fs::path empty = dir.path / "empty.db";
  test::write_text(empty, "");
  CHECK(open_error(empty, OpenMode::read_only).message.find("empty") != std::string::npos);
  CHECK(test::slurp(empty).empty());
  // Only create mode (import) may make an empty file a corpus: to enhance, an empty
  // file is a corpus truncated to nothing, not one to start afresh.
  CHECK(open_error(empty, OpenMode::read_write).message.find("empty") != std::string::npos);
  CHECK(test::slurp(empty).empty());
  CHECK(open_ok(empty, OpenMode::create).clip_count().ok());
  CHECK(open_error(dir.path, OpenMode::create).message.find("folder") != std::string::npos);
}

TEST_CASE("corpus schema: read-only opening never changes the file") {
  test::TempDir dir("schema-ro");
  const fs::path p = corpus_with_one_clip(dir);
  const motion::Animation a = test::tiny_animation();
  const std::string bytes = test::slurp(p);
  const auto mtime = fs::last_write_time(p);
  {
    Corpus ro = open_ok(p, OpenMode::read_only);
    CHECK(ro.list_clips()->size() == 1);
    CHECK(coverage(ro)->cells.size() == 1);
    CHECK(ro.load_animation(1).ok());
    const auto w = ro.insert_clip(clip_of(a, "run", "sad", "1"));
    REQUIRE(!w.ok());
    CHECK(w.error().message.find("read-only") != std::string::npos);
    CHECK(!ro.set_neutral_style("normal", true).ok());
    // The connection itself is read-only, not just the API in front of it.
    const Status raw = ro.database().exec("INSERT INTO meta (key, value) VALUES ('x', 'y')");
    REQUIRE(!raw.ok());
    CHECK(raw.error().message.find("readonly") != std::string::npos);
  }
  CHECK(test::slurp(p) == bytes);
  CHECK(fs::last_write_time(p) == mtime);
}

TEST_CASE("corpus insert: duplicates, label and name clashes, provenance, jobs and shared skeletons") {
  test::TempDir dir("insert");
  Corpus c = open_ok(dir.path / "c.db");
  const motion::Animation a = test::tiny_animation(3, 0.0);
  const motion::Animation b = test::tiny_animation(4, 1.0);
  const motion::Animation g = test::tiny_animation(5, 2.0);
  const motion::Animation other_skeleton = test::tiny_animation(3, 0.0, 12.0);

  const InsertOutcome first = insert_ok(c, clip_of(a, "walk", "happy", "001"));
  CHECK(!first.duplicate);
  CHECK(first.hash == content_hash(a));
  // Same content, other labels: a duplicate of the stored clip, nothing written.
  const InsertOutcome again = insert_ok(c, clip_of(a, "run", "sad", "9"));
  CHECK(again.duplicate);
  CHECK(again.clip_id == first.clip_id);
  CHECK(again.describe() == "duplicate of clip " + std::to_string(first.clip_id) + " (same content hash)");
  // Other content under taken labels, or under a taken export name, is a conflict.
  NewClip clash = clip_of(b, "walk", "happy", "001", "fresh_name");
  clash.source_path = "b.bvh";
  const auto take_clash = c.insert_clip(clash);
  REQUIRE(!take_clash.ok());
  CHECK(take_clash.error().code == ErrorCode::conflict);
  CHECK(take_clash.error().file == "b.bvh");
  CHECK(take_clash.error().message.find("take '001' already belong to clip 1") != std::string::npos);
  const auto name_clash = c.insert_clip(clip_of(b, "walk", "happy", "002", "walk_happy_001"));
  REQUIRE(!name_clash.ok());
  CHECK(name_clash.error().message.find("clip name 'walk_happy_001'") != std::string::npos);
  CHECK(*c.clip_count() == 1);

  const InsertOutcome second = insert_ok(c, clip_of(b, "walk", "happy", "002"));
  NewClip gen = clip_of(g, "walk", "sad", "gen1");
  gen.origin = Origin::generated;
  gen.provenance = nlohmann::json{{"source_clip", second.clip_id}, {"method", "spectral"}};
  const InsertOutcome generated = insert_ok(c, gen);
  insert_ok(c, clip_of(other_skeleton, "kick", "happy", "001"));
  const motion::Animation six = test::tiny_animation(6);
  NewClip orphan = clip_of(six, "kick", "sad", "001");
  orphan.job_id = 42;  // no such job
  CHECK(!c.insert_clip(orphan).ok());
  CHECK(*c.clip_count() == 4);

  // Records, filters, provenance.
  const auto all = c.list_clips();
  REQUIRE(all->size() == 4);
  CHECK((*all)[0].name == "walk_happy_001");
  CHECK((*all)[0].skeleton_id == (*all)[1].skeleton_id);
  CHECK((*all)[3].skeleton_id != (*all)[0].skeleton_id);
  CHECK((*all)[1].frame_count == 4);
  CHECK((*all)[1].fps == doctest::Approx(20));
  CHECK((*all)[1].duration() == doctest::Approx(0.2));
  CHECK(!(*all)[0].source_path.has_value());
  CHECK(c.list_clips({.action = std::string("walk")})->size() == 3);
  CHECK(c.list_clips({.action = std::string("walk"), .style = std::string("sad")})->size() == 1);
  const auto gens = c.list_clips({.origin = Origin::generated});
  REQUIRE(gens->size() == 1);
  CHECK(gens->front().id == generated.clip_id);
  const auto prov = c.provenance(generated.clip_id);
  REQUIRE(prov.ok());
  REQUIRE(prov->has_value());
  CHECK((**prov)["method"] == "spectral");
  CHECK(!c.provenance(first.clip_id)->has_value());
  CHECK(c.clip(99).error().code == ErrorCode::not_found);
  CHECK(c.skeleton((*all)[0].skeleton_id)->joint_count == 2);

  // Loading gives the values back bit for bit, and clips of one skeleton share it.
  const auto la = c.load_animation(first.clip_id);
  const auto lb = c.load_animation(second.clip_id);
  REQUIRE_MESSAGE(la.ok(), la.error().to_string());
  REQUIRE(lb.ok());
  CHECK(la->values == a.values);
  CHECK(la->frame_time == a.frame_time);
  CHECK(la->skeleton == lb->skeleton);
  CHECK(content_hash(*la) == first.hash);
  CHECK(c.load_animation(99).error().code == ErrorCode::not_found);

  // Coverage counts by origin and lists the empty cells.
  const auto cov = coverage(c);
  REQUIRE(cov.ok());
  CHECK(cov->actions == std::vector<std::string>{"kick", "walk"});
  CHECK(cov->styles == std::vector<std::string>{"happy", "sad"});
  REQUIRE(cov->find("walk", "happy"));
  CHECK(cov->find("walk", "happy")->captured == 2);
  CHECK(cov->find("walk", "sad")->generated == 1);
  CHECK(cov->find("walk", "sad")->captured == 0);
  REQUIRE(cov->missing.size() == 1);
  CHECK(cov->missing[0].action == "kick");
  CHECK(cov->missing[0].style == "sad");
  CHECK(cov->neutral == "neutral");
}

TEST_CASE("corpus insert: a batch is all or nothing") {
  test::TempDir dir("batch");
  Corpus c = open_ok(dir.path / "c.db");
  const motion::Animation a = test::tiny_animation(3, 0.0), b = test::tiny_animation(3, 1.0);
  const std::vector<NewClip> bad = {clip_of(a, "walk", "happy", "1"), clip_of(b, "walk", "happy", "1")};
  CHECK(!c.insert_clips(bad).ok());
  CHECK(*c.clip_count() == 0);
  const std::vector<NewClip> good = {clip_of(a, "walk", "happy", "1"), clip_of(b, "walk", "happy", "2"),
                                     clip_of(a, "run", "happy", "1")};
  const auto out = c.insert_clips(good);
  REQUIRE(out.ok());
  CHECK(!(*out)[1].duplicate);
  CHECK((*out)[2].duplicate);  // a duplicate inside the batch
  CHECK(*c.clip_count() == 2);
}

TEST_CASE("corpus neutral style: stored once, changing it needs force, and it must be a label") {
  test::TempDir dir("neutral");
  Corpus c = open_ok(dir.path / "c.db");
  REQUIRE(c.set_neutral_style("Normal", false).ok());
  CHECK(**c.neutral_style() == "normal");
  CHECK(c.set_neutral_style("normal", false).ok());
  const Status change = c.set_neutral_style("neutral", false);
  REQUIRE(!change.ok());
  CHECK(change.error().code == ErrorCode::conflict);
  CHECK(**c.neutral_style() == "normal");
  REQUIRE(c.set_neutral_style("neutral", true).ok());
  CHECK(**c.neutral_style() == "neutral");
  CHECK(!c.set_neutral_style("bad style", true).ok());
  CHECK(coverage(c)->neutral == "neutral");
}

TEST_CASE("corpus load: damaged frames or skeletons are caught by their hashes") {
  test::TempDir dir("damage");
  const fs::path p = corpus_with_one_clip(dir);
  // Same length, other bytes: only the content hash can tell.
  test::exec_sql(p, "UPDATE clips SET frames = randomblob(length(frames))");
  {
    Corpus c = open_ok(p, OpenMode::read_only);
    const auto r = c.load_animation(1);
    REQUIRE(!r.ok());
    CHECK(r.error().message.find("content hash") != std::string::npos);
    CHECK(r.error().file == p.string());
  }
  test::exec_sql(p, "UPDATE skeletons SET hierarchy = replace(hierarchy, 'Leg', 'Arm')");
  Corpus c = open_ok(p, OpenMode::read_only);
  const auto r = c.load_animation(1);
  REQUIRE(!r.ok());
  CHECK(r.error().message.find("does not match its hash") != std::string::npos);
  // The CHECK constraints keep unsafe labels out even when SQL goes around the API.
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(p.string().c_str(), &db) == SQLITE_OK);
  CHECK(sqlite3_exec(db, "UPDATE clips SET action = '../up'", nullptr, nullptr, nullptr) != SQLITE_OK);
  CHECK(sqlite3_exec(db, "UPDATE clips SET name = 'a/b'", nullptr, nullptr, nullptr) != SQLITE_OK);
  sqlite3_close(db);
}

TEST_CASE("corpus: a clip inserted with a precomputed blob and hash reads back identically, and a wrong-sized blob is refused") {
  test::TempDir dir("corpus-precomputed");
  auto c = Corpus::open((dir.path / "c.db").string(), OpenMode::create);
  REQUIRE(c.ok());
  const motion::Animation a = test::tiny_animation(4, 1.0);
  const std::vector<unsigned char> blob = encode_frames(a);
  NewClip nc{&a, {"tiny", "walk", "neutral", "001"}, Origin::captured, "", {}, {}};
  nc.frames_blob = &blob;
  nc.content_hash = content_hash(a);
  auto out = c->insert_clip(nc);
  REQUIRE_MESSAGE(out.ok(), out.error().to_string());
  CHECK(out->hash == content_hash(a));
  auto back = c->load_animation(out->clip_id);  // re-checks the stored hash
  REQUIRE(back.ok());
  CHECK(back->values == a.values);
  const std::vector<unsigned char> short_blob(blob.begin(), blob.end() - 8);
  const motion::Animation b = test::tiny_animation(4, 2.0);
  NewClip bad{&b, {"tiny2", "walk", "neutral", "002"}, Origin::captured, "", {}, {}};
  bad.frames_blob = &short_blob;
  CHECK(!c->insert_clip(bad).ok());
  CHECK(*c->clip_count() == 1);
}

TEST_CASE("corpus: a clip listing reads the clips_record index, not the rows whose frames come first") {
  // Corpus::list_clips on a fresh connection (an empty page cache): the pages it reads
  // are counted. With the version 3 index it reads a few index pages; without it, every
  // row's frames blob overflow chain stands between the record and its hash and origin.
  test::TempDir dir("corpus-record-index");
  const fs::path db = dir.path / "c.db", bare = dir.path / "bare.db";
  make_procedural_corpus(db, 0, 30.0);  // 30 s clips: several 64 KiB pages each
  CHECK(test::sql_count(db, "SELECT count(*) FROM sqlite_master WHERE type = 'index' AND name = 'clips_record'") == 1);
  const long long clips = test::sql_count(db, "SELECT count(*) FROM clips");
  REQUIRE(clips > 3);
  const long long page_size = test::sql_count(db, "PRAGMA page_size");
  const long long blob_bytes = test::sql_count(db, "SELECT sum(length(frames)) FROM clips");
  REQUIRE(blob_bytes > 2 * page_size * clips);  // the frames span several pages per clip
  fs::copy_file(db, bare);
  test::exec_sql(bare, "DROP INDEX clips_record");
  auto pages_read = [](const fs::path& file) {
    auto c = Corpus::open(file.string(), OpenMode::read_only);
    REQUIRE(c.ok());
    int now = 0, high = 0;
    REQUIRE(sqlite3_db_status(c->database().handle(), SQLITE_DBSTATUS_CACHE_MISS, &now, &high, 1) == SQLITE_OK);
    const auto listed = c->list_clips({});
    REQUIRE(listed.ok());
    REQUIRE(sqlite3_db_status(c->database().handle(), SQLITE_DBSTATUS_CACHE_MISS, &now, &high, 0) == SQLITE_OK);
    return std::pair<long long, int>(static_cast<long long>(listed->size()), now);
  };
  const auto [with_n, with_reads] = pages_read(db);
  const auto [bare_n, bare_reads] = pages_read(bare);
  CHECK(with_n == clips);
  CHECK(bare_n == clips);
  CAPTURE(with_reads);
  CAPTURE(bare_reads);
  CHECK(with_reads < clips);             // a few index pages and the skeletons
  CHECK(bare_reads > blob_bytes / page_size / 2);  // about every frames blob's overflow pages
}
