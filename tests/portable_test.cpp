// The portable export form (bvh/portable.hpp) and the writer's hygiene: every joint's
// world position is the same whether a reader adds position channels to the OFFSET
// (three.js) or lets them replace it (Blender, our FK); every exported file is one a
// strict third-party reader takes (checked by an independent line-level checker).
#include <doctest/doctest.h>

#include "cli_support.hpp"
#include "corpus_support.hpp"
#include "portable_support.hpp"
#include "stylefill/bvh/portable.hpp"
#include "stylefill/bvh/reader.hpp"
#include "stylefill/bvh/writer.hpp"
#include "stylefill/corpus/corpus.hpp"
#include "stylefill/motion/builder.hpp"
#include "stylefill/motion/euler.hpp"
#include "stylefill/motion/fk.hpp"

using namespace stylefill;
namespace fs = std::filesystem;

namespace {

// World positions as an additive reader computes them (three.js BVHLoader): the local
// translation is OFFSET + the position channels, never a replacement. Frame-major.
std::vector<Eigen::Vector3d> additive_world_positions(const motion::Animation& anim) {
  const motion::Skeleton& sk = *anim.skeleton;
  const int J = sk.joint_count();
  std::vector<Eigen::Vector3d> out(static_cast<std::size_t>(anim.frame_count) * J);
  std::vector<Eigen::Matrix3d> rot(J);
  for (int f = 0; f < anim.frame_count; ++f) {
    for (int j = 0; j < J; ++j) {
      Eigen::Vector3d t = sk.joint(j).offset;
      const auto chans = sk.channels(j);
      for (std::size_t k = 0; k < chans.size(); ++k)
        if (!bvh::is_rotation(chans[k]))
          t[bvh::channel_axis(chans[k])] += anim.at(sk.channel_begin(j) + static_cast<int>(k), f);
      const Eigen::Matrix3d R = motion::local_rotation(anim, j, f);
      const int p = sk.parent(j);
      Eigen::Vector3d& pos = out[static_cast<std::size_t>(f) * J + j];
      if (p < 0) {
        rot[j] = R;
        pos = t;
      } else {
        rot[j] = rot[p] * R;
        pos = rot[p] * t + out[static_cast<std::size_t>(f) * J + p];
      }
    }
  }
  return out;
}

double max_distance(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  REQUIRE(a.size() == b.size());
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, (a[i] - b[i]).norm());
  return m;
}

motion::Animation build(const bvh::BvhDocument& doc) {
  auto a = motion::build_animation(doc);
  if (!a.ok()) FAIL(a.error().to_string());
  return std::move(a).value();
}

// A skeleton with every case: a moving root, a joint with constant position channels
// that differ from its OFFSET (as Bandai's), one with a moving partial position
// (Yposition only), one with rotations only, and an End Site.
bvh::BvhDocument mixed_document(int frames) {
  const std::string text =
      "HIERARCHY\nROOT root\n{\nOFFSET 1 2 3\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
      "JOINT Hips\n{\nOFFSET 0 93.9 -3\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
      "JOINT Bob\n{\nOFFSET 4 5 6\nCHANNELS 4 Xrotation Yposition Zrotation Yrotation\n"
      "JOINT Arm\n{\nOFFSET 7 0 0\nCHANNELS 3 Zrotation Yrotation Xrotation\nEnd Site\n{\nOFFSET 0 9 0\n}\n}\n}\n}\n}\n"
      "MOTION\nFrames: 1\nFrame Time: 0.05\n0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n";
  bvh::BvhDocument doc = bvh::read_bvh(std::string_view(text), "mixed.bvh").value();
  doc.frame_count = frames;
  doc.frames.assign(static_cast<std::size_t>(frames) * 19, 0.0);
  for (int f = 0; f < frames; ++f) {
    double* row = doc.frames.data() + static_cast<std::size_t>(f) * 19;
    const double t = 0.1 * f;
    const double v[19] = {10 * t, 90 + std::sin(t), -5 * t, 20 * std::sin(t), 5, 30 * t,  // root
                          12.5, 80.25, -2, 10 * std::cos(t), -4, 3,                 // Hips: constant position
                          15 * t, 5 + std::sin(3 * t), 7, -8 * t,                   // Bob: Yposition moves
                          40 * std::sin(t), 2, -3};                                 // Arm
    std::copy(v, v + 19, row);
  }
  REQUIRE(doc.validate().ok());
  return doc;
}

}  // namespace

TEST_CASE("portable form: constant position channels fold into the OFFSET, moving ones keep all three with OFFSET 0") {
  const bvh::BvhDocument doc = mixed_document(40);
  CHECK(!bvh::is_portable(doc));
  bvh::PortableReport rep;
  const bvh::BvhDocument p = bvh::make_portable(doc, &rep);
  REQUIRE(p.validate().ok());
  CHECK(bvh::is_portable(p));
  CHECK(rep.folded == 1);  // Hips
  CHECK(rep.zeroed == 2);  // root, Bob
  using bvh::Channel;
  CHECK(p.joints[0].offset == bvh::Vec3{0, 0, 0});
  CHECK(p.joints[0].channels == doc.joints[0].channels);
  CHECK(p.joints[1].offset == bvh::Vec3{12.5, 80.25, -2});
  CHECK(p.joints[1].channels == std::vector<Channel>{Channel::Zrotation, Channel::Xrotation, Channel::Yrotation});
  CHECK(p.joints[2].offset == bvh::Vec3{0, 0, 0});
  CHECK(p.joints[2].channels == std::vector<Channel>{Channel::Xposition, Channel::Zposition, Channel::Xrotation,
                                                     Channel::Yposition, Channel::Zrotation, Channel::Yrotation});
  CHECK(p.joints[3].offset == doc.joints[3].offset);
  CHECK(p.joints[3].channels == doc.joints[3].channels);
  CHECK(p.joints[3].end_site == doc.joints[3].end_site);
  CHECK(p.channel_count() == 19 - 3 + 2);

  // Both reader conventions agree on the portable form, and agree with the original
  // under ours; on the original they disagree (what the portable form is for).
  const motion::Animation a = build(doc), b = build(p);
  const auto ours = motion::world_positions(a);
  const double tol = test::tolerances()["portable_world_position_rel"].get<double>() * motion::skeleton_height(a);
  CHECK(max_distance(motion::world_positions(b), ours) <= tol);
  CHECK(max_distance(additive_world_positions(b), ours) <= tol);
  CHECK(max_distance(additive_world_positions(a), ours) > 10.0);
  // Idempotent, and written text that reads back to itself.
  const bvh::BvhDocument again = bvh::make_portable(p);
  CHECK(bvh::write_bvh(again) == bvh::write_bvh(p));
  CHECK(test::hygiene_problem(bvh::write_bvh(p)) == "");
}

TEST_CASE("portable names: path syntax becomes '_', one to one, and a collision is refused naming both joints") {
  CHECK(bvh::portable_joint_name("mixamorig:Hips") == "mixamorig_Hips");
  CHECK(bvh::portable_joint_name("a:b.c/d[0]\\e") == "a_b_c_d_0__e");
  CHECK(bvh::portable_joint_name("Leg_L-2}~") == "Leg_L-2}~");
  for (char c = 0x21; c < 0x7f; ++c) CHECK(bvh::is_binding_syntax(c) == (std::string_view(":./[]\\").find(c) != std::string_view::npos));

  bvh::BvhDocument doc = mixed_document(3);  // root, Hips, Bob, Arm
  doc.source = "rig.bvh";
  for (auto& j : doc.joints) j.name = "mixamorig:" + j.name;
  doc.joints[3].name = "Arm.L";
  bvh::PortableReport rep;
  const auto p = bvh::portable_clip(doc, &rep);
  REQUIRE_MESSAGE(p.ok(), p.error().to_string());
  const std::vector<std::pair<std::string, std::string>> want = {
      {"mixamorig:root", "mixamorig_root"}, {"mixamorig:Hips", "mixamorig_Hips"}, {"mixamorig:Bob", "mixamorig_Bob"},
      {"Arm.L", "Arm_L"}};
  REQUIRE(p->renamed.size() == want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    CHECK(p->renamed[i].stored == want[i].first);
    CHECK(p->renamed[i].portable == want[i].second);
    CHECK(p->doc.joints[i].name == want[i].second);
  }
  // Only the names change: the positions are make_portable's.
  bvh::BvhDocument same = bvh::make_portable(doc);
  for (std::size_t i = 0; i < same.joints.size(); ++i) same.joints[i].name = p->doc.joints[i].name;
  CHECK(bvh::write_bvh(same) == bvh::write_bvh(p->doc));
  CHECK(rep.folded == 1);
  // Names without path syntax are not listed; a second pass renames nothing.
  doc.joints[2].name = "Bob";
  CHECK(bvh::portable_joint_names(doc).value().size() == 3);
  CHECK(bvh::portable_joint_names(p->doc).value().empty());

  // Two stored names, one portable name: refused, naming both, in joint order.
  for (const auto& [a, b] : std::vector<std::pair<std::string, std::string>>{{"a:b", "a_b"}, {"a:b", "a.b"}, {"a_b", "a/b"}}) {
    CAPTURE(a + " " + b);
    doc.joints[1].name = a;
    doc.joints[3].name = b;
    const auto bad = bvh::portable_clip(doc);
    REQUIRE(!bad.ok());
    CHECK(bad.error().code == ErrorCode::validation);
    CHECK(bad.error().file == "rig.bvh");
    CHECK_MESSAGE(bad.error().message.find("joints '" + a + "' and '" + b + "' would both be named 'a_b'") != std::string::npos,
                  bad.error().message);
  }
  // A stored name import would refuse (from a corpus imported under another rule) has no portable form.
  doc.joints[1].name = "Spine Lower";
  doc.joints[3].name = "Arm";
  const auto spaced = bvh::portable_joint_names(doc);
  REQUIRE(!spaced.ok());
  CHECK(spaced.error().message.find("'Spine Lower' contains whitespace") != std::string::npos);
}

TEST_CASE("writer hygiene: the independent checker catches what strict readers refuse") {
  const std::string good = bvh::write_bvh(mixed_document(3));
  REQUIRE(test::hygiene_problem(good) == "");
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"JOINT Hips\n", "JOINT rig:Hips\n"}, {"JOINT Hips\n", "JOINT Hips Lower\n"}, {"JOINT Bob\n", "JOINT Hips\n"},
           {"Frames: 3", "Frames:3"}, {"Frame Time: ", "Frame Time:"}, {"\n0 90 ", "\n0 nan "},
           {"\n0 90 ", "\n0 90,5 "}, {"OFFSET 1 2 3\n", "{ OFFSET 1 2 3\n"}, {"CHANNELS 4", "CHANNELS 5"},
           {"Frames: 3", "Frames: 4"}, {"\nMOTION", "\r\nMOTION"}}) {
    const std::string change = from + " -> " + to;
    CAPTURE(change);
    std::string bad = good;
    const auto at = bad.find(from);
    REQUIRE(at != std::string::npos);
    bad.replace(at, from.size(), to);
    CHECK(test::hygiene_problem(bad) != "");
  }
  // The stored form keeps path syntax in names (what import takes), not whitespace or a brace.
  const auto with = [&](const std::string& name) {
    std::string t = good;
    return t.replace(t.find("JOINT Hips\n"), 11, "JOINT " + name + "\n");
  };
  CHECK(test::hygiene_problem(with("rig:Hips"), test::NameRule::stored) == "");
  CHECK(test::hygiene_problem(with("a.b/c[0]\\d"), test::NameRule::stored) == "");
  CHECK(test::hygiene_problem(with("Hips Lower"), test::NameRule::stored) != "");
  CHECK(test::hygiene_problem(with("Hips{"), test::NameRule::stored) != "");
}

TEST_CASE("export --portable (Bandai): every frame of the 174 captured and 126 generated clips keeps its world positions, through a re-import too") {
  const test::TempDir tmp("portable-bandai");
  const auto db = test::filled_bandai_corpus(tmp.path);
  if (!db) return;
  const fs::path plain = tmp.path / "plain", portable = tmp.path / "portable";
  REQUIRE(test::run_cli({"export", db->string(), plain.string()}, tmp.path / "log").code == 0);
  const test::CliRun ex = test::run_cli({"export", db->string(), portable.string(), "--portable"}, tmp.path / "log");
  REQUIRE_MESSAGE(ex.code == 0, ex.err);
  const nlohmann::json manifest = nlohmann::json::parse(test::slurp(portable / "manifest.json"));
  CHECK(manifest["form"] == "portable");
  CHECK(nlohmann::json::parse(test::slurp(plain / "manifest.json"))["form"] == "stored");
  REQUIRE(manifest["clips"].size() == 300);

  auto corpus = corpus::Corpus::open(db->string(), corpus::OpenMode::read_only);
  REQUIRE(corpus.ok());
  const double rel = test::tolerances()["portable_world_position_rel"].get<double>();
  int generated = 0, folded_joints = 0;
  double worst = 0;
  for (const auto& e : manifest["clips"]) {
    const std::string path = e["path"];
    CAPTURE(path);
    CHECK(e["form"] == "portable");
    generated += e["origin"] == "generated";
    const motion::Animation stored = corpus->load_animation(e["id"].get<std::int64_t>()).value();
    const std::string text = test::slurp(portable / path);
    CHECK(test::hygiene_problem(text) == "");
    CHECK(test::hygiene_problem(test::slurp(plain / path)) == "");
    const bvh::BvhDocument doc = bvh::read_bvh(std::string_view(text), path).value();
    CHECK(bvh::is_portable(doc));
    // Bandai: 6 channels on all 22 joints; joint_Root and Hips (the moving one) keep
    // them, the other 20 fold.
    for (const auto& j : doc.joints) folded_joints += j.parent >= 0 && j.channels.size() == 3;
    const motion::Animation back = build(doc);
    const auto want = motion::world_positions(stored);
    const double h = motion::skeleton_height(stored);
    const double d = std::max(max_distance(motion::world_positions(back), want), max_distance(additive_world_positions(back), want));
    worst = std::max(worst, d / h);
    CHECK(d <= rel * h);
  }
  CHECK(generated == 126);
  CHECK(folded_joints == 300 * 20);
  MESSAGE("portable export of Bandai-1: worst world-position difference " << worst << " x skeleton height, both reader conventions");

  // Importing the portable files gives the same world positions as the originals.
  const fs::path back_db = tmp.path / "back.db";
  const test::CliRun imp = test::run_cli({"import", back_db.string(), portable.string(), "--labels",
                                          test::manifest_labels_csv(portable).string(), "--neutral", "normal"},
                                         tmp.path / "log");
  REQUIRE_MESSAGE(imp.code == 0, imp.err);
  auto back = corpus::Corpus::open(back_db.string(), corpus::OpenMode::read_only);
  REQUIRE(back.ok());
  const auto clips = back->list_clips().value();
  CHECK(clips.size() == 300);
  std::map<std::string, std::int64_t> by_cell;  // action/style/take -> id in the filled corpus
  const std::vector<corpus::ClipRecord> originals = corpus->list_clips().value();
  for (const auto& r : originals) by_cell[r.action + "/" + r.style + "/" + r.take] = r.id;
  for (const auto& r : clips) {
    const std::string key = r.action + "/" + r.style + "/" + r.take;
    CAPTURE(key);
    REQUIRE(by_cell.count(key));
    const motion::Animation orig = corpus->load_animation(by_cell[key]).value();
    const motion::Animation re = back->load_animation(r.id).value();
    CHECK(max_distance(motion::world_positions(re), motion::world_positions(orig)) <= rel * motion::skeleton_height(orig));
  }
}

TEST_CASE("three.js client (Bandai): the portable export of all 300 clips plays with our FK's world positions, and the plain export shows the OFFSET disagreement") {
  const test::TempDir tmp("three-bandai");
  const auto db = test::filled_bandai_corpus(tmp.path);
  if (!db || !test::three_available()) return;
  const fs::path portable = tmp.path / "portable", plain = tmp.path / "plain";
  REQUIRE(test::run_cli({"export", db->string(), portable.string(), "--portable"}, tmp.path / "log").code == 0);
  REQUIRE(test::run_cli({"export", db->string(), plain.string()}, tmp.path / "log").code == 0);

  const test::ThreeResult ok = test::three_check(*db, portable, tmp.path);
  CHECK(ok.code == 0);
  CHECK(ok.summary["clips"] == 300);
  CHECK(ok.summary["compared"] == 300 * 22 * 3);  // 22 joints, 3 frames
  CHECK(ok.summary["parse_errors"].empty());
  CHECK(ok.summary["nonfinite"].empty());
  CHECK(ok.summary["mismatch_count"] == 0);

  // The stored form parses without an error, but three.js adds the position channels
  // to the OFFSET where Bandai means them to replace it: bones twice their length.
  const test::ThreeResult off = test::three_check(*db, plain, tmp.path);
  CHECK(off.code == 1);
  CHECK(off.summary["parse_errors"].empty());
  CHECK(off.summary["nonfinite"].empty());
  CHECK(off.summary["mismatch_count"].get<int>() > 300 * 22 * 3 / 2);
  CHECK(off.summary["worst_rel"].get<double>() > 1.0);
}

TEST_CASE("three.js client (procedural demo corpus): the portable export of the filled corpus plays with our FK's world positions") {
  const test::TempDir tmp("three-demo");
  const fs::path db = test::synth_corpus(tmp.path);
  if (!test::three_available()) return;
  REQUIRE(test::run_cli({"enhance", db.string(), "--quiet"}, tmp.path / "log").code == 0);
  const fs::path portable = tmp.path / "portable";
  REQUIRE(test::run_cli({"export", db.string(), portable.string(), "--portable"}, tmp.path / "log").code == 0);
  const test::ThreeResult ok = test::three_check(db, portable, tmp.path);
  CHECK(ok.code == 0);
  CHECK(ok.summary["clips"] == 16);  // 13 captured, 3 generated
  CHECK(ok.summary["parse_errors"].empty());
  CHECK(ok.summary["mismatch_count"] == 0);
}
