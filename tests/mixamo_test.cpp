// Rigs from the common tools (Mixamo's "mixamorig:Hips", MotionBuilder's
// "Character1:Hips") import with their names as they are, fill like any other
// skeleton, export byte for byte, and play in three.js from the portable export, whose
// renames the manifest records; a rename that would merge two joints is refused.
#include <doctest/doctest.h>

#include <map>
#include <set>

#include "cli_support.hpp"
#include "corpus_support.hpp"
#include "portable_support.hpp"
#include "stylefill/corpus/corpus.hpp"

using namespace stylefill;
namespace fs = std::filesystem;

namespace mixamo_test_support {

// `text` with every ROOT and JOINT name prefixed by "mixamorig:", as Mixamo names its
// joints; nothing else changes (the MOTION section is copied as it is).
std::string mixamo_named(const std::string& text) {
  std::string out;
  out.reserve(text.size() + 4096);
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    std::string line = text.substr(at, end - at);
    const std::size_t b = line.find_first_not_of(" \t");
    for (const std::string kw : {"ROOT ", "JOINT "})
      if (b != std::string::npos && line.compare(b, kw.size(), kw) == 0) line.insert(b + kw.size(), "mixamorig:");
    out += line;
    if (end == text.size()) break;
    out += '\n';
    if (line.rfind("MOTION", 0) == 0) {
      out += text.substr(end + 1);
      break;
    }
    at = end + 1;
  }
  return out;
}

// Every clip of the corpus at `db`.
std::vector<corpus::ClipRecord> clips_of(const fs::path& db) {
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(c.ok());
  return c->list_clips().value();
}

}  // namespace mixamo_test_support

using namespace mixamo_test_support;

TEST_CASE("namespaced rigs: a portable export whose renames would merge two joints is refused by name, and nothing is written") {
  const test::TempDir tmp("mixamo-collision");
  const std::string t = test::tiny_bvh();
  test::write_text(tmp.path / "in" / "dataset-1_walk_happy_001.bvh", test::replace_once(t, "ROOT Hips", "ROOT rig:Hips"));
  test::write_text(tmp.path / "in" / "dataset-1_walk_sad_001.bvh",
                   test::replace_once(test::replace_once(t, "ROOT Hips", "ROOT a:b"), "JOINT Leg", "JOINT a_b"));
  const fs::path db = tmp.path / "c.db";
  const test::CliRun imp = test::run_cli({"import", db.string(), (tmp.path / "in").string()}, tmp.path / "log");
  REQUIRE_MESSAGE(imp.code == 0, imp.err);
  const std::vector<corpus::ClipRecord> clips = clips_of(db);
  REQUIRE(clips.size() == 2);
  const corpus::ClipRecord& sad = clips[1];
  REQUIRE(sad.name == "dataset-1_walk_sad_001");

  // The stored form writes both names as they are.
  const fs::path plain = tmp.path / "plain";
  REQUIRE(test::run_cli({"export", db.string(), plain.string()}, tmp.path / "log").code == 0);
  const std::string text = test::slurp(plain / "walk" / "sad" / "dataset-1_walk_sad_001.bvh");
  CHECK(text.find("ROOT a:b\n") != std::string::npos);
  CHECK(text.find("JOINT a_b\n") != std::string::npos);
  CHECK(test::hygiene_problem(text, test::NameRule::stored) == "");

  // The portable form would name both 'a_b': refused after the first clip was written,
  // into a new folder and over an earlier export alike, and neither is touched.
  const fs::path fresh = tmp.path / "portable";
  const test::CliRun bad = test::run_cli({"export", db.string(), fresh.string(), "--portable"}, tmp.path / "log");
  CHECK(bad.code == 1);
  CHECK_MESSAGE(bad.err.find("clip " + std::to_string(sad.id) + ": cannot write clip 'dataset-1_walk_sad_001' in the "
                             "portable form: joints 'a:b' and 'a_b' would both be named 'a_b'") != std::string::npos,
                bad.err);
  CHECK(!fs::exists(fresh));
  const std::string before = test::slurp(plain / "manifest.json");
  CHECK(test::run_cli({"export", db.string(), plain.string(), "--portable", "--force"}, tmp.path / "log").code == 1);
  CHECK(test::slurp(plain / "manifest.json") == before);
  for (const auto& e : fs::directory_iterator(tmp.path))
    CHECK_MESSAGE(e.path().filename().string().find(".stylefill-export-") == std::string::npos, e.path().string());
}

TEST_CASE("namespaced rigs (Bandai): Mixamo-named copies import, fill as their own skeleton, export byte for byte, and play in three.js from the portable export") {
  const auto data = test::bandai_dir();
  if (!data) return;
  const test::TempDir tmp("mixamo-bandai");
  // The real bow clips (all 15 styles) and kick (neutral only), and Mixamo-named copies
  // of them as the actions mixamo-bow and mixamo-kick: each skeleton has 14 cells to fill.
  std::vector<std::string> args = {"import", (tmp.path / "c.db").string()};
  const fs::path copies = tmp.path / "mixamo";
  int copied = 0;
  for (const fs::path& f : test::bandai_files()) {
    const std::string name = f.filename().string();
    const bool bow = name.rfind("dataset-1_bow_", 0) == 0, kick = name == "dataset-1_kick_normal_001.bvh";
    if (!bow && !kick) continue;
    args.push_back(f.string());
    const std::string renamed = mixamo_named(test::slurp(f));
    REQUIRE(renamed.find("ROOT mixamorig:joint_Root\n") != std::string::npos);
    REQUIRE(renamed.find("JOINT mixamorig:Foot_L") != std::string::npos);
    test::write_text(copies / ("dataset-1_mixamo-" + name.substr(std::string("dataset-1_").size())), renamed);
    ++copied;
  }
  REQUIRE(copied == 16);
  args.push_back(copies.string());
  for (const std::string a : {"--name-template", "dataset-1_{action}_{style}_{take}.bvh", "--neutral", "normal"})
    args.push_back(a);
  const fs::path db = tmp.path / "c.db";
  const test::CliRun imp = test::run_cli(args, tmp.path / "log");
  REQUIRE_MESSAGE(imp.code == 0, imp.err);
  CHECK(imp.out.find("imported 32, skipped 0 (already present), rejected 0") != std::string::npos);
  const test::CliRun fill = test::run_cli({"enhance", db.string(), "--quiet"}, tmp.path / "log");
  REQUIRE_MESSAGE(fill.code == 0, fill.err);

  // The Mixamo skeleton fills its 14 kick cells from its own bow clips, with the frames,
  // foot cleanup included (it finds mixamorig:Foot_L), of the original's fills.
  auto corpus = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(corpus.ok());
  const std::vector<corpus::ClipRecord> clips = corpus->list_clips().value();
  std::map<std::string, const corpus::ClipRecord*> generated;  // "kick/angry" or "mixamo-kick/angry"
  for (const corpus::ClipRecord& r : clips)
    if (r.origin == corpus::Origin::generated) generated[r.action + "/" + r.style] = &r;
  REQUIRE(generated.size() == 28);
  for (const auto& [cell, r] : generated) {
    if (cell.rfind("mixamo-", 0) != 0) continue;
    CAPTURE(cell);
    REQUIRE(generated.count(cell.substr(7)));
    const corpus::ClipRecord& original = *generated.at(cell.substr(7));
    const motion::Animation a = corpus->load_animation(r->id).value(), b = corpus->load_animation(original.id).value();
    CHECK(a.skeleton->joint(0).name == "mixamorig:joint_Root");
    CHECK(a.skeleton->joint(16).name == "mixamorig:Foot_L");
    CHECK(a.values == b.values);
    const nlohmann::json prov = corpus->provenance(r->id).value().value(), orig = corpus->provenance(original.id).value().value();
    for (const auto& u : prov["used"]) CHECK(u["action"].get<std::string>().rfind("mixamo-", 0) == 0);
    CHECK(prov["quality"]["legs"] == 2);
    CHECK(prov["quality"] == orig["quality"]);
  }

  // Plain export: the names byte for byte, and a re-import gives every content hash back.
  const fs::path plain = tmp.path / "plain";
  REQUIRE(test::run_cli({"export", db.string(), plain.string()}, tmp.path / "log").code == 0);
  const nlohmann::json plain_manifest = nlohmann::json::parse(test::slurp(plain / "manifest.json"));
  for (const auto& e : plain_manifest["clips"]) CHECK(!e.contains("joint_renames"));  // nothing renamed
  const std::string kick = test::slurp(plain / "mixamo-kick" / "angry" / "dataset-1_mixamo-kick_normal_001--angry.bvh");
  CHECK(kick.find("ROOT mixamorig:joint_Root\n") != std::string::npos);
  CHECK(kick.find("JOINT mixamorig:Foot_L\n") != std::string::npos);
  CHECK(test::hygiene_problem(kick, test::NameRule::stored) == "");
  const fs::path back_db = tmp.path / "back.db";
  const test::CliRun back = test::run_cli(
      {"import", back_db.string(), plain.string(), "--labels", test::manifest_labels_csv(plain).string(), "--neutral", "normal"},
      tmp.path / "log");
  REQUIRE_MESSAGE(back.code == 0, back.err);
  std::multiset<std::string> hashes, back_hashes;
  for (const corpus::ClipRecord& r : clips) hashes.insert(r.hash);
  for (const corpus::ClipRecord& r : clips_of(back_db)) back_hashes.insert(r.hash);
  CHECK(back_hashes.size() == 60);
  CHECK(back_hashes == hashes);

  // Portable export: each Mixamo clip's 22 joints renamed in its manifest entry
  // ("mixamorig:Hips" -> "mixamorig_Hips"), the Bandai ones not at all; the files hold
  // the portable names only.
  const fs::path portable = tmp.path / "portable";
  const test::CliRun ex = test::run_cli({"export", db.string(), portable.string(), "--portable"}, tmp.path / "log");
  REQUIRE_MESSAGE(ex.code == 0, ex.err);
  const nlohmann::json manifest = nlohmann::json::parse(test::slurp(portable / "manifest.json"));
  int renamed_clips = 0;
  for (const auto& e : manifest["clips"]) {
    const std::string path = e["path"];
    CAPTURE(path);
    const bool mixamo = e["action"].get<std::string>().rfind("mixamo-", 0) == 0;
    const nlohmann::json renames = e.value("joint_renames", nlohmann::json());
    REQUIRE(renames.is_object());
    const std::string text = test::slurp(portable / path);
    CHECK(test::hygiene_problem(text) == "");
    if (!mixamo) {
      CHECK(renames.empty());
      CHECK(text.find("JOINT Foot_L\n") != std::string::npos);
      continue;
    }
    ++renamed_clips;
    REQUIRE(renames.size() == 22);
    CHECK(renames.value("mixamorig:joint_Root", "") == "mixamorig_joint_Root");
    CHECK(renames.value("mixamorig:Foot_L", "") == "mixamorig_Foot_L");
    std::set<std::string> names;
    for (const auto& [stored, to] : renames.items()) {
      CHECK(to == stored.substr(0, 9) + "_" + stored.substr(10));
      const std::string name = to.get<std::string>() + "\n";
      CHECK((text.find("JOINT " + name) != std::string::npos || text.find("ROOT " + name) != std::string::npos));
      names.insert(to.get<std::string>());
    }
    CHECK(names.size() == 22);  // one to one
    CHECK(text.find("mixamorig:") == std::string::npos);
  }
  CHECK(renamed_clips == 30);

  // three.js plays every clip of both skeletons with our FK's world positions.
  if (!test::three_available()) return;
  const test::ThreeResult ok = test::three_check(db, portable, tmp.path);
  CHECK(ok.code == 0);
  CHECK(ok.summary["clips"] == 60);
  CHECK(ok.summary["compared"] == 60 * 22 * 3);
  CHECK(ok.summary["parse_errors"].empty());
  CHECK(ok.summary["mismatch_count"] == 0);
  CHECK(ok.summary["unbound_tracks"] == 0);

  // Why the portable form renames: the same files with "mixamorig:" put back parse in
  // three.js, but it binds "mixamorig:Hips.quaternion" to a node "Hips", so no Mixamo
  // joint moves.
  const fs::path unmapped = tmp.path / "unmapped";
  nlohmann::json only_mixamo = manifest;
  only_mixamo["clips"] = nlohmann::json::array();
  for (nlohmann::json e : manifest["clips"]) {
    if (e["joint_renames"].empty()) continue;
    std::string text = test::slurp(portable / e["path"].get<std::string>());
    for (std::size_t at; (at = text.find("mixamorig_")) != std::string::npos;) text[at + 9] = ':';
    test::write_text(unmapped / e["path"].get<std::string>(), text);
    e.erase("joint_renames");
    only_mixamo["clips"].push_back(e);
  }
  test::write_text(unmapped / "manifest.json", only_mixamo.dump());
  const test::ThreeResult off = test::three_check(db, unmapped, tmp.path);
  CHECK(off.code == 1);
  CHECK(off.summary["clips"] == 30);
  CHECK(off.summary["parse_errors"].empty());
  CHECK(off.summary["unbound_tracks"] == 30 * 22 * 2);  // position and quaternion of every joint
  CHECK(off.summary["mismatch_count"].get<int>() > 30 * 22 * 3 / 2);
}
