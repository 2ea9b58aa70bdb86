// Import and export of a corpus: malformed and badly labelled files, strict mode,
// the real Bandai-Namco clips, and an export that re-imports to the same content.
#include <doctest/doctest.h>

#include <chrono>
#include <set>

#include "corpus_support.hpp"
#include "stylefill/corpus/coverage.hpp"
#include "stylefill/corpus/export.hpp"
#include "stylefill/corpus/importer.hpp"

using namespace stylefill;
using namespace stylefill::corpus;
namespace fs = std::filesystem;

namespace {

const Labeler& bandai_labeler() {
  static const Labeler l = Labeler::from_template(kDefaultNameTemplate).value();
  return l;
}

Corpus open_new(const fs::path& p) {
  auto c = Corpus::open(p.string(), OpenMode::create);
  REQUIRE_MESSAGE(c.ok(), c.error().to_string());
  return std::move(c).value();
}

ImportReport import_ok(Corpus& c, const std::vector<std::string>& paths, bool strict = false) {
  auto files = collect_bvh_files(paths);
  REQUIRE_MESSAGE(files.ok(), files.error().to_string());
  ImportOptions o;
  o.strict = strict;
  auto rep = import_files(c, *files, bandai_labeler(), o);
  REQUIRE_MESSAGE(rep.ok(), rep.error().to_string());
  return std::move(rep).value();
}

std::set<std::string> hashes(const Corpus& c) {
  const auto clips = c.list_clips();
  REQUIRE(clips.ok());
  std::set<std::string> out;
  for (const ClipRecord& r : *clips) out.insert(r.hash);
  return out;
}

// A folder with one malformed BVH of each kind, badly labelled files, and good ones.
struct MixedFolder {
  test::TempDir dir{"mixed"};
  int bad = 0;
  MixedFolder() {
    for (const auto& b : test::malformed_bvhs()) {
      test::write_text(dir.path / ("dataset-1_broken_" + b.kind + "_001.bvh"), b.text);
      ++bad;
    }
    const std::string good = test::tiny_bvh(3, 100.0);
    for (const std::string name : {"dataset-1_Kick!_x_001.bvh", "dataset-1_a b_x_001.bvh", "dataset-1_q_\"x\"_001.bvh",
                                   "dataset-1_walk_happy_001 .bvh", "nomatch.BVH"}) {
      test::write_text(dir.path / "labels" / name, good);
      ++bad;
    }
    test::write_text(dir.path / "labels" / ("dataset-1_" + std::string(65, 'a') + "_x_001.bvh"), good);
    ++bad;
    test::write_text(dir.path / "good" / "dataset-1_walk_happy_001.bvh", test::tiny_bvh(3, 0.0));
    test::write_text(dir.path / "good" / "dataset-1_WALK_Sad_001.bvh", test::tiny_bvh(3, 1.0));  // lower-cased
    test::write_text(dir.path / "good" / "notes.txt", "not a clip");
  }
};

}  // namespace

TEST_CASE("corpus collect: folders recursively, *.bvh in any case, sorted, without repeats") {
  MixedFolder m;
  const auto files = collect_bvh_files({m.dir.path.string(), (m.dir.path / "good/dataset-1_walk_happy_001.bvh").string()});
  REQUIRE(files.ok());
  CHECK(files->size() == static_cast<std::size_t>(m.bad + 2));
  CHECK(std::is_sorted(files->begin(), files->end()));
  CHECK(std::none_of(files->begin(), files->end(), [](const std::string& f) { return f.ends_with(".txt"); }));
  const auto missing = collect_bvh_files({(m.dir.path / "nope").string()});
  REQUIRE(!missing.ok());
  CHECK(missing.error().file == (m.dir.path / "nope").string());
}

TEST_CASE("corpus import: every malformed or badly labelled file is rejected by name, the good ones go in") {
  MixedFolder m;
  Corpus c = open_new(m.dir.path / "c.db");
  const ImportReport rep = import_ok(c, {m.dir.path.string()});
  CHECK(rep.imported == 2);
  CHECK(rep.skipped == 0);
  CHECK(rep.rejected == m.bad);
  CHECK(!rep.interrupted);
  for (const FileResult& f : rep.files) {
    CAPTURE(f.file);
    if (f.file.find("/good/") != std::string::npos) {
      CHECK(f.status == FileStatus::imported);
      continue;
    }
    REQUIRE(f.status == FileStatus::rejected);
    REQUIRE(f.error.has_value());
    CHECK(f.error->file == f.file);
    // Parse errors point at a line; label errors are about the name.
    if (f.file.find("_broken_") != std::string::npos) CHECK_MESSAGE(f.error->line > 0, f.error->to_string());
  }
  const auto cov = coverage(c);
  CHECK(cov->styles == std::vector<std::string>{"happy", "sad"});
  CHECK(cov->actions == std::vector<std::string>{"walk"});
  // Re-import: the good files are duplicates now, the bad ones still rejected.
  const ImportReport again = import_ok(c, {m.dir.path.string()});
  CHECK(again.imported == 0);
  CHECK(again.skipped == 2);
  CHECK(again.rejected == m.bad);
}

TEST_CASE("corpus import: strict mode stores nothing when one file is bad, everything when all are good") {
  MixedFolder m;
  Corpus c = open_new(m.dir.path / "c.db");
  REQUIRE(import_ok(c, {(m.dir.path / "good" / "dataset-1_walk_happy_001.bvh").string()}).imported == 1);
  const auto before = hashes(c);
  const ImportReport rep = import_ok(c, {m.dir.path.string()}, true);
  CHECK(rep.imported == 0);
  CHECK(rep.rejected == m.bad);
  CHECK(hashes(c) == before);
  for (const FileResult& f : rep.files)
    if (f.file.find("/good/") != std::string::npos) CHECK(f.status == FileStatus::not_imported);
  // A clash found only inside the transaction rolls back the whole batch.
  test::TempDir clash("strict-clash");
  test::write_text(clash.path / "a" / "dataset-1_run_sad_001.bvh", test::tiny_bvh(3, 5.0));
  test::write_text(clash.path / "b" / "dataset-1_run_sad_001.bvh", test::tiny_bvh(3, 6.0));
  const ImportReport r2 = import_ok(c, {clash.path.string()}, true);
  CHECK(r2.imported == 0);
  CHECK(r2.rejected == 1);
  CHECK(hashes(c) == before);
  const ImportReport r3 = import_ok(c, {(m.dir.path / "good").string()}, true);
  CHECK(r3.imported == 1);
  CHECK(r3.skipped == 1);
}

TEST_CASE("corpus import: a cancel flag stops between files") {
  MixedFolder m;
  Corpus c = open_new(m.dir.path / "c.db");
  std::atomic<bool> cancel{false};
  ImportOptions o;
  o.cancel = &cancel;
  o.progress = [&](std::size_t done, std::size_t) {
    if (done == 3) cancel = true;
  };
  const auto files = collect_bvh_files({m.dir.path.string()});
  const auto rep = import_files(c, *files, bandai_labeler(), o);
  REQUIRE(rep.ok());
  CHECK(rep->interrupted);
  CHECK(rep->imported + rep->skipped + rep->rejected == 3);
}

TEST_CASE("corpus import: files parsed in parallel rounds are stored and reported in the order given, each new clip handed over once in id order") {
  // 70 files: more than two parse rounds, with bad files at the rounds' edges.
  test::TempDir dir("import-rounds");
  const std::set<int> bad = {0, 31, 32, 63, 69};
  for (int i = 0; i < 70; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "dataset-1_walk_happy_%03d.bvh", i);
    test::write_text(dir.path / "all" / name, bad.count(i) ? std::string("HIERARCHY\nROOT Hips\n{\n") : test::tiny_bvh(3, 1.0 + i));
    if (!bad.count(i)) test::write_text(dir.path / "good" / name, test::tiny_bvh(3, 1.0 + i));
  }
  {  // strict, every file good: one transaction, handed over in id order
    Corpus c = open_new(dir.path / "strict-good.db");
    const auto files = collect_bvh_files({(dir.path / "good").string()});
    REQUIRE(files.ok());
    ImportOptions o;
    o.strict = true;
    std::vector<std::int64_t> handed;
    o.stored = [&](const InsertOutcome& out, const ClipLabels&, const motion::Animation&) { handed.push_back(out.clip_id); };
    const auto rep = import_files(c, *files, bandai_labeler(), o);
    REQUIRE(rep.ok());
    CHECK(rep->imported == 65);
    std::vector<std::int64_t> ids;
    for (const FileResult& f : rep->files) ids.push_back(f.clip_id);
    CHECK(std::is_sorted(ids.begin(), ids.end()));
    CHECK(handed == ids);
  }
  for (const bool strict : {false, true}) {
    CAPTURE(strict);
    Corpus c = open_new(dir.path / (strict ? "strict.db" : "each.db"));
    const auto files = collect_bvh_files({(dir.path / "all").string()});
    REQUIRE(files.ok());
    ImportOptions o;
    o.strict = strict;
    std::vector<std::int64_t> handed;
    o.stored = [&](const InsertOutcome& out, const ClipLabels&, const motion::Animation& a) {
      CHECK(a.frame_count == 3);
      handed.push_back(out.clip_id);
    };
    const auto rep = import_files(c, *files, bandai_labeler(), o);
    REQUIRE(rep.ok());
    REQUIRE(rep->files.size() == 70);
    for (int i = 0; i < 70; ++i) {
      CAPTURE(i);
      CHECK(rep->files[i].file == (*files)[i]);
      const FileStatus want = bad.count(i) ? FileStatus::rejected : strict ? FileStatus::not_imported : FileStatus::imported;
      CHECK(rep->files[i].status == want);
    }
    CHECK(rep->rejected == 5);
    if (strict) {
      CHECK(handed.empty());  // nothing stored
      continue;
    }
    CHECK(rep->imported == 65);
    // Stored in file order: ids rise with the take, and `stored` saw each once.
    std::vector<std::int64_t> ids;
    for (const FileResult& f : rep->files)
      if (f.status == FileStatus::imported) ids.push_back(f.clip_id);
    CHECK(std::is_sorted(ids.begin(), ids.end()));
    CHECK(handed == ids);
  }
}

TEST_CASE("corpus import (Bandai): 174 clips, 16 actions x 15 styles, 84 missing cells, re-import skips all") {
  const auto dir = test::bandai_dir();
  if (!dir) return;
  test::TempDir tmp("bandai-import");
  Corpus c = open_new(tmp.path / "c.db");
  REQUIRE(c.set_neutral_style("normal", false).ok());
  const auto t0 = std::chrono::steady_clock::now();
  const ImportReport rep = import_ok(c, {dir->string()});
  MESSAGE("import of 174 files: " << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
                                  << " s");
  CHECK(rep.imported == 174);
  CHECK(rep.rejected == 0);
  CHECK(*c.clip_count() == 174);

  const auto cov = coverage(c);
  REQUIRE(cov.ok());
  CHECK(cov->neutral == "normal");
  CHECK(cov->actions.size() == 16);
  CHECK(cov->styles.size() == 15);
  CHECK(std::find(cov->actions.begin(), cov->actions.end(), "dance-short") != cov->actions.end());
  CHECK(std::find(cov->styles.begin(), cov->styles.end(), "not-confident") != cov->styles.end());
  std::set<std::pair<std::string, std::string>> expect_missing;
  for (const char* a : {"call", "dance-short", "kick", "punch", "respond", "slash"})
    for (const std::string& s : cov->styles)
      if (s != "normal") expect_missing.insert({a, s});
  std::set<std::pair<std::string, std::string>> missing;
  for (const MissingCell& m : cov->missing) missing.insert({m.action, m.style});
  CHECK(cov->missing.size() == 84);
  CHECK(missing == expect_missing);
  REQUIRE(cov->find("walk", "happy"));
  CHECK(cov->find("walk", "happy")->captured == 2);
  CHECK(cov->find("call", "normal")->captured == 2);

  const ImportReport again = import_ok(c, {dir->string()});
  CHECK(again.imported == 0);
  CHECK(again.skipped == 174);
  CHECK(*c.clip_count() == 174);
}

TEST_CASE("corpus export (Bandai): the export re-imports to the same content hashes and digest") {
  const auto dir = test::bandai_dir();
  if (!dir) return;
  test::TempDir tmp("bandai-export");
  Corpus c = open_new(tmp.path / "a.db");
  REQUIRE(import_ok(c, {dir->string()}).imported == 174);
  const fs::path out = tmp.path / "out";
  const auto rep = export_corpus(c, out.string());
  REQUIRE_MESSAGE(rep.ok(), rep.error().to_string());
  CHECK(rep->clips == 174);
  CHECK(fs::exists(out / "walk-back" / "not-confident" / "dataset-1_walk-back_not-confident_001.bvh"));
  const auto manifest = nlohmann::json::parse(test::slurp(out / "manifest.json"));
  CHECK(manifest["clips"].size() == 174);
  CHECK(manifest["corpus_digest"] == rep->digest);
  CHECK(manifest["neutral_style"] == "neutral");
  for (const auto& e : manifest["clips"]) REQUIRE(fs::is_regular_file(out / e["path"].get<std::string>()));

  Corpus back = open_new(tmp.path / "b.db");
  const ImportReport again = import_ok(back, {out.string()});
  CHECK(again.imported == 174);
  CHECK(hashes(back) == hashes(c));
  CHECK(corpus_digest(back.list_clips().value()) == rep->digest);
  // Exporting again needs force; a generated-only export of a captured corpus is empty.
  CHECK(export_corpus(c, out.string()).error().code == ErrorCode::conflict);
  const auto gen = export_corpus(c, (tmp.path / "gen").string(), {.generated_only = true});
  REQUIRE(gen.ok());
  CHECK(gen->clips == 0);
}

TEST_CASE("corpus export: reads one snapshot, so clips deleted while it writes are still exported whole") {
  test::TempDir tmp("export-snapshot");
  const fs::path db = tmp.path / "c.db";
  Corpus c = open_new(db);
  std::vector<motion::Animation> anims;
  for (int i = 0; i < 4; ++i) anims.push_back(test::tiny_animation(3, 10.0 * i));
  for (int i = 0; i < 4; ++i) {
    NewClip n;
    n.animation = &anims[i];
    n.labels = {"clip_" + std::to_string(i), "walk", i < 2 ? "neutral" : "happy", std::to_string(i)};
    if (i >= 2) {
      n.origin = Origin::generated;
      n.provenance = nlohmann::json{{"n", i}};
    }
    REQUIRE(c.insert_clip(n).ok());
  }
  const std::string digest = corpus_digest(*c.list_clips());
  // After the first file, another connection deletes the generated clips (as
  // `enhance --regenerate` does) and adds one.
  bool changed = false;
  ExportOptions o;
  o.progress = [&](int done, int total) {
    CHECK(total == 4);
    if (done != 1) return;
    Corpus writer = [&] {
      auto w = Corpus::open(db.string(), OpenMode::read_write);
      REQUIRE(w.ok());
      return std::move(w).value();
    }();
    REQUIRE(writer.database().exec("DELETE FROM clips WHERE origin = 'generated'").ok());
    const motion::Animation extra = test::tiny_animation(5, 99.0);
    NewClip n;
    n.animation = &extra;
    n.labels = {"late", "walk", "neutral", "9"};
    REQUIRE(writer.insert_clip(n).ok());
    changed = true;
  };
  const auto rep = export_corpus(c, (tmp.path / "out").string(), o);
  REQUIRE_MESSAGE(rep.ok(), rep.error().to_string());
  CHECK(changed);
  CHECK(rep->clips == 4);
  CHECK(rep->digest == digest);
  const auto m = nlohmann::json::parse(test::slurp(tmp.path / "out" / "manifest.json"));
  REQUIRE(m["clips"].size() == 4);
  CHECK(m["clips"][3]["provenance"]["n"] == 3);
  for (int i = 0; i < 4; ++i) CHECK(fs::is_regular_file(tmp.path / "out" / m["clips"][i]["path"].get<std::string>()));
  CHECK(*c.clip_count() == 3);  // the live corpus did change
}
