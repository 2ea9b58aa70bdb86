// The portable export form (bvh/portable.hpp) and the writer's hygiene: every joint's
// world position is the same whether a reader adds position channels to the OFFSET
// (three.js) or lets them replace it (Blender, our FK); every exported file is one a
// strict third-party reader takes (checked by an independent line-level checker).
#include <doctest/doctest.h>

#include <sys/wait.h>

#include <clocale>
#include <cstdio>
#include <regex>
#include <set>
#include <sstream>

#include "cli_support.hpp"
#include "corpus_support.hpp"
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

// A line-level check of a BVH file, independent of our reader, of what strict readers
// need: braces, OFFSET and CHANNELS on lines of their own; joint names of one token,
// unique and free of ': . / [ ]'; whitespace after "Frames:" and "Frame Time:"; one
// frame per line with exactly the declared number of C-locale, finite numbers; LF only.
// Returns "" or the first problem, with its line number.
std::string hygiene_problem(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  int n = 0, channels = 0, frames = -1, frame_lines = 0;
  bool motion = false, frame_time = false;
  std::set<std::string> names;
  const std::regex name_line(R"(^(ROOT|JOINT) ([^\s:./\[\]\\]+)$)"), offset(R"(^OFFSET( \S+){3}$)"),
      chans(R"(^CHANNELS (\d)((?: [XYZ](?:position|rotation))*)$)"), frames_re(R"(^Frames:[ \t]+(\d+)$)"),
      time_re(R"(^Frame Time:[ \t]+(\S+)$)");
  auto number_ok = [](const std::string& tok) {
    if (tok.find_first_not_of("0123456789+-.eE") != std::string::npos) return false;  // no nan, inf, ','
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    return *end == '\0' && std::isfinite(v);
  };
  auto numbers = [&](const std::string& s, int skip) {
    std::istringstream ss(s);
    std::string tok;
    int count = 0;
    for (int i = 0; ss >> tok; ++i)
      if (i >= skip) {
        if (!number_ok(tok)) return -1;
        ++count;
      }
    return count;
  };
  while (std::getline(in, line)) {
    ++n;
    const std::string where = "line " + std::to_string(n) + ": ";
    if (line.find('\r') != std::string::npos) return where + "CR";
    const std::size_t b = line.find_first_not_of(" \t");
    const std::string t = b == std::string::npos ? "" : line.substr(b);
    std::smatch m;
    if (!motion) {
      if (t == "MOTION") {
        motion = true;
      } else if (t.find('{') != std::string::npos || t.find('}') != std::string::npos) {
        if (t != "{" && t != "}") return where + "a brace shares its line";
      } else if (std::regex_match(t, m, name_line)) {
        if (!names.insert(m[2]).second) return where + "duplicate joint name " + m[2].str();
      } else if (t.rfind("OFFSET", 0) == 0) {
        if (!std::regex_match(t, offset) || numbers(t, 1) != 3) return where + "bad OFFSET";
      } else if (std::regex_match(t, m, chans)) {
        const int k = std::stoi(m[1]);
        if (numbers(m[2], 0) != -1 && k != 0) return where + "bad CHANNELS";  // names, not numbers
        std::istringstream ss(m[2]);
        std::string c;
        int listed = 0;
        while (ss >> c) ++listed;
        if (listed != k) return where + "CHANNELS count differs from the list";
        channels += k;
      } else if (t != "HIERARCHY" && t != "End Site") {
        return where + "unexpected '" + t + "'";
      }
    } else if (frames < 0) {
      if (!std::regex_match(t, m, frames_re)) return where + "expected 'Frames: N'";
      frames = std::stoi(m[1]);
    } else if (!frame_time) {
      if (!std::regex_match(t, m, time_re) || !number_ok(m[1])) return where + "expected 'Frame Time: T'";
      frame_time = true;
    } else {
      if (numbers(t, 0) != channels) return where + "frame without exactly " + std::to_string(channels) + " numbers";
      ++frame_lines;
    }
  }
  if (frame_lines != frames || frames < 1) return "frame lines " + std::to_string(frame_lines) + " for Frames: " + std::to_string(frames);
  return "";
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
  CHECK(hygiene_problem(bvh::write_bvh(p)) == "");
}

TEST_CASE("writer hygiene: the independent checker catches what strict readers refuse") {
  const std::string good = bvh::write_bvh(mixed_document(3));
  REQUIRE(hygiene_problem(good) == "");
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
    CHECK(hygiene_problem(bad) != "");
  }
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
    CHECK(hygiene_problem(text) == "");
    CHECK(hygiene_problem(test::slurp(plain / path)) == "");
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
  // The manifest's labels, as a --labels CSV (paths relative to the CSV's folder).
  std::string csv = "path,action,style,take\n";
  for (const auto& e : manifest["clips"])
    csv += e["path"].get<std::string>() + "," + e["action"].get<std::string>() + "," + e["style"].get<std::string>() +
           "," + e["take"].get<std::string>() + "\n";
  test::write_text(portable / "labels.csv", csv);
  const fs::path back_db = tmp.path / "back.db";
  const test::CliRun imp = test::run_cli({"import", back_db.string(), portable.string(), "--labels",
                                          (portable / "labels.csv").string(), "--neutral", "normal"},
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

// ---- three.js's BVHLoader as a client (tests/clients/three_check.mjs) ----

namespace {

// Node and three from tests/clients (scripts/install-deps.sh); false after a skip
// message, or a failure when STYLEFILL_REQUIRE_CLIENTS=1 (set by .ci/run).
bool three_available() {
  const fs::path three = fs::path(STYLEFILL_SOURCE_DIR) / "tests" / "clients" / "node_modules" / "three" / "package.json";
  const bool node = std::system("command -v node > /dev/null 2>&1") == 0;
  if (node && fs::exists(three)) return true;
  const std::string why = !node ? "node is not installed" : "three is not installed in tests/clients";
  const char* req = std::getenv("STYLEFILL_REQUIRE_CLIENTS");
  if (req && std::string_view(req) == "1") FAIL("STYLEFILL_REQUIRE_CLIENTS=1 but " << why << " (scripts/install-deps.sh)");
  MESSAGE("skipping the three.js client test: " << why << " (run scripts/install-deps.sh)");
  return false;
}

struct ThreeResult {
  int code = -1;
  nlohmann::json summary;
};

// Writes what our FK says for every clip of the export at its first, middle and last
// frame (from the stored clip in the corpus, not the exported file), and has three.js
// play the exported files.
ThreeResult three_check(const fs::path& db, const fs::path& exported, const fs::path& work) {
  auto corpus = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(corpus.ok());
  const nlohmann::json manifest = nlohmann::json::parse(test::slurp(exported / "manifest.json"));
  nlohmann::json expected = {{"tolerance_rel", test::tolerances()["three_js_world_position_rel"]},
                             {"clips", nlohmann::json::array()}};
  for (const auto& e : manifest["clips"]) {
    const motion::Animation a = corpus->load_animation(e["id"].get<std::int64_t>()).value();
    const auto world = motion::world_positions(a);
    const int J = a.skeleton->joint_count(), n = a.frame_count;
    const std::vector<int> frames = {0, n / 2, n - 1};
    nlohmann::json positions = nlohmann::json::object();
    for (int j = 0; j < J; ++j) {
      nlohmann::json per = nlohmann::json::array();
      for (int f : frames) {
        const Eigen::Vector3d& p = world[static_cast<std::size_t>(f) * J + j];
        per.push_back({p.x(), p.y(), p.z()});
      }
      positions[a.skeleton->joint(j).name] = per;
    }
    expected["clips"].push_back({{"file", (exported / e["path"].get<std::string>()).string()},
                                 {"height", motion::skeleton_height(a)},
                                 {"frame_time", a.frame_time},
                                 {"frames", frames},
                                 {"positions", positions}});
  }
  const fs::path in = work / "expected.json";
  test::write_text(in, expected.dump());
  const std::string script = (fs::path(STYLEFILL_SOURCE_DIR) / "tests" / "clients" / "three_check.mjs").string();
  const std::string cmd = "node " + test::shell_quote(script) + " " + test::shell_quote(in.string()) + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  REQUIRE(p);
  std::string text;
  char buf[4096];
  while (std::size_t got = std::fread(buf, 1, sizeof buf, p)) text.append(buf, got);
  const int status = ::pclose(p);
  ThreeResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.summary = nlohmann::json::parse(text, nullptr, false);
  REQUIRE_MESSAGE(!r.summary.is_discarded(), "three_check.mjs printed: " << text);
  r.summary.erase("mismatches");  // shown by count
  MESSAGE("three.js r" << r.summary["three"].get<std::string>() << " on " << exported.filename().string() << ": "
                       << r.summary.dump());
  return r;
}

}  // namespace

TEST_CASE("three.js client (Bandai): the portable export of all 300 clips plays with our FK's world positions, and the plain export shows the OFFSET disagreement") {
  const test::TempDir tmp("three-bandai");
  const auto db = test::filled_bandai_corpus(tmp.path);
  if (!db || !three_available()) return;
  const fs::path portable = tmp.path / "portable", plain = tmp.path / "plain";
  REQUIRE(test::run_cli({"export", db->string(), portable.string(), "--portable"}, tmp.path / "log").code == 0);
  REQUIRE(test::run_cli({"export", db->string(), plain.string()}, tmp.path / "log").code == 0);

  const ThreeResult ok = three_check(*db, portable, tmp.path);
  CHECK(ok.code == 0);
  CHECK(ok.summary["clips"] == 300);
  CHECK(ok.summary["compared"] == 300 * 22 * 3);  // 22 joints, 3 frames
  CHECK(ok.summary["parse_errors"].empty());
  CHECK(ok.summary["nonfinite"].empty());
  CHECK(ok.summary["mismatch_count"] == 0);

  // The stored form parses without an error, but three.js adds the position channels
  // to the OFFSET where Bandai means them to replace it: bones twice their length.
  const ThreeResult off = three_check(*db, plain, tmp.path);
  CHECK(off.code == 1);
  CHECK(off.summary["parse_errors"].empty());
  CHECK(off.summary["nonfinite"].empty());
  CHECK(off.summary["mismatch_count"].get<int>() > 300 * 22 * 3 / 2);
  CHECK(off.summary["worst_rel"].get<double>() > 1.0);
}

TEST_CASE("three.js client (procedural demo corpus): the portable export of the filled corpus plays with our FK's world positions") {
  const test::TempDir tmp("three-demo");
  const fs::path db = test::synth_corpus(tmp.path);
  if (!three_available()) return;
  REQUIRE(test::run_cli({"enhance", db.string(), "--quiet"}, tmp.path / "log").code == 0);
  const fs::path portable = tmp.path / "portable";
  REQUIRE(test::run_cli({"export", db.string(), portable.string(), "--portable"}, tmp.path / "log").code == 0);
  const ThreeResult ok = three_check(db, portable, tmp.path);
  CHECK(ok.code == 0);
  CHECK(ok.summary["clips"] == 16);  // 13 captured, 3 generated
  CHECK(ok.summary["parse_errors"].empty());
  CHECK(ok.summary["mismatch_count"] == 0);
}
