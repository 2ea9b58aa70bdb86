// The heterogeneous benchmark (eval --heterogeneous): joining two clips
// (motion/splice.hpp) keeps each part, moves the second on the floor, blends the
// overlap without a jump; the harness scores each segment, measures identity, lets no
// hidden clip reach the synthesis, and refuses bad pairs.
#include <doctest/doctest.h>

#include <cmath>
#include <map>
#include <set>

#include "cli_support.hpp"
#include "eval_support.hpp"
#include "stylefill/eval/heterogeneous.hpp"
#include "stylefill/motion/euler.hpp"
#include "stylefill/motion/fk.hpp"
#include "stylefill/motion/splice.hpp"

using namespace stylefill;
namespace fs = std::filesystem;

namespace {

motion::Animation clip(const std::string& action, double seconds, int take = 1) {
  auto a = motion::procedural_action(action, seconds, 30, take);
  REQUIRE(a.ok());
  return std::move(*a);
}

// Largest frame-to-frame move of any joint, in heights.
double largest_step(const motion::Animation& a, int from, int to) {
  const auto p = motion::world_positions(a);
  const int J = a.skeleton->joint_count();
  const double h = motion::skeleton_height(a);
  double worst = 0;
  for (int f = std::max(1, from); f < to; ++f)
    for (int j = 0; j < J; ++j) worst = std::max(worst, (p[f * J + j] - p[(f - 1) * J + j]).norm() / h);
  return worst;
}

eval::HeterogeneousReport run(const fs::path& db, const std::vector<std::string>& methods,
                              std::vector<std::pair<std::string, std::string>> pairs) {
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(c.ok());
  eval::HeterogeneousOptions o;
  o.families = "gait=walk+march";
  o.pairs = std::move(pairs);
  o.threads = 2;
  for (const auto& m : methods) {
    auto spec = eval::parse_method_spec(m);
    REQUIRE(spec.ok());
    o.methods.push_back(*spec);
  }
  auto rep = eval::run_heterogeneous(*c, o);
  REQUIRE_MESSAGE(rep.ok(), (rep.ok() ? std::string() : rep.error().to_string()));
  return std::move(*rep);
}

}  // namespace

TEST_CASE("splice: the parts are kept, the second moves on the floor, the overlap has no jump") {
  const motion::Animation a = clip("walk", 2.0), b = clip("wave", 2.5);
  const int c = 15;
  auto j = motion::splice(a, b, c);
  REQUIRE(j.ok());
  CHECK(j->frame_count == a.frame_count + b.frame_count - c);
  const motion::Skeleton& s = *a.skeleton;
  // Before the overlap: a, exactly.
  for (int ch = 0; ch < s.channel_count(); ++ch)
    for (int f = 0; f < a.frame_count - c; ++f) REQUIRE(j->at(ch, f) == a.at(ch, f));
  // After it: b, its root moved on the floor (X, Z) by one constant, the rest equal up to whole turns.
  const int x = s.channel_begin(0), z = s.channel_begin(0) + 2;
  REQUIRE(s.channel(x) == motion::Channel::Xposition);
  REQUIRE(s.channel(z) == motion::Channel::Zposition);
  const double dx = a.at(x, a.frame_count - c) - b.at(x, 0), dz = a.at(z, a.frame_count - c) - b.at(z, 0);
  for (int ch = 0; ch < s.channel_count(); ++ch)
    if (!bvh::is_rotation(s.channel(ch)))
      for (int i = c; i < b.frame_count; ++i)
        REQUIRE(j->at(ch, a.frame_count - c + i) == doctest::Approx(b.at(ch, i) + (ch == x ? dx : ch == z ? dz : 0.0)).epsilon(1e-12));
  // Rotations: the same rotation as b's (the Euler triple may be the other one).
  for (int jt = 0; jt < s.joint_count(); ++jt) {
    std::vector<int> rc;
    motion::EulerOrder order{};
    for (int k = 0; k < static_cast<int>(s.channels(jt).size()); ++k)
      if (bvh::is_rotation(s.channels(jt)[k])) {
        if (rc.size() < 3) order[rc.size()] = bvh::channel_axis(s.channels(jt)[k]);
        rc.push_back(s.channel_begin(jt) + k);
      }
    REQUIRE(rc.size() == 3);
    for (int i = c; i < b.frame_count; ++i) {
      const int f = a.frame_count - c + i;
      const Eigen::Matrix3d got = motion::euler_to_matrix(order, {j->at(rc[0], f), j->at(rc[1], f), j->at(rc[2], f)});
      const Eigen::Matrix3d want = motion::euler_to_matrix(order, {b.at(rc[0], i), b.at(rc[1], i), b.at(rc[2], i)});
      REQUIRE((got - want).norm() < 1e-9);
    }
  }
  // No joint moves through the overlap faster than either clip moves on its own.
  const double own = std::max(largest_step(a, 0, a.frame_count), largest_step(b, 0, b.frame_count));
  const double seam = largest_step(*j, a.frame_count - c - 1, a.frame_count + 1);
  MESSAGE("largest step per frame: " << own << " heights in the clips, " << seam << " across the overlap");
  CHECK(seam < 1.5 * own);
  // b captured 500 units away lands in the same place: the floor move takes it there.
  motion::Animation far = b;
  for (double& v : far.channel(x)) v += 500;
  auto k = motion::splice(a, far, c);
  REQUIRE(k.ok());
  CHECK(largest_step(*k, a.frame_count - c - 1, a.frame_count + 1) == doctest::Approx(seam).epsilon(1e-9));
  // Control: with no overlap the pose changes at once, and the seam check sees the jump.
  auto hard = motion::splice(a, b, 0);
  REQUIRE(hard.ok());
  CHECK(hard->frame_count == a.frame_count + b.frame_count);
  // b's first frame lands one step of a's last velocity past a's end.
  const int Ta = a.frame_count;
  CHECK(hard->at(x, Ta) == doctest::Approx(2 * a.at(x, Ta - 1) - a.at(x, Ta - 2)).epsilon(1e-12));
  CHECK(hard->at(z, Ta) == doctest::Approx(2 * a.at(z, Ta - 1) - a.at(z, Ta - 2)).epsilon(1e-12));
  CHECK(largest_step(*hard, a.frame_count - 1, a.frame_count + 1) > 1.5 * own);
}

TEST_CASE("splice: the overlap slerps a joint's rotation, and bad inputs are refused") {
  motion::Animation a = clip("walk", 1.0), b = a;
  const motion::Skeleton& s = *a.skeleton;
  const int j = s.find("Spine");
  REQUIRE(j >= 0);
  const int first = s.channel_begin(j);
  int rot = -1;
  for (int k = 0; k < static_cast<int>(s.channels(j).size()); ++k)
    if (bvh::is_rotation(s.channels(j)[k])) {
      rot = first + k;
      break;
    }
  REQUIRE(rot >= 0);
  // One axis only: 0° in a, 80° in b, so frame i of the overlap sits at 80·(i+1)/(c+1).
  for (int ch = s.channel_begin(j); ch < s.channel_begin(j) + static_cast<int>(s.channels(j).size()); ++ch)
    if (bvh::is_rotation(s.channel(ch))) {
      for (double& v : a.channel(ch)) v = 0;
      for (double& v : b.channel(ch)) v = ch == rot ? 80 : 0;
    }
  const int c = 4;
  auto out = motion::splice(a, b, c);
  REQUIRE(out.ok());
  for (int i = 0; i < c; ++i) CHECK(out->at(rot, a.frame_count - c + i) == doctest::Approx(80.0 * (i + 1) / (c + 1)).epsilon(1e-9));

  CHECK(!motion::splice(a, b, -1).ok());
  CHECK(!motion::splice(a, b, a.frame_count).ok());
  motion::Animation slow = b;
  slow.frame_time *= 2;
  CHECK(motion::splice(a, slow, 3).error().message.find("frame times") != std::string::npos);
  motion::Animation cut = motion::slice_frames(a, 2, 9);
  CHECK(cut.frame_count == 7);
  CHECK(cut.at(rot, 0) == a.at(rot, 2));
}

TEST_CASE("heterogeneous (procedural): per-segment scores, identity measured, hidden clips reach no output") {
  test::TempDir dir("hetero");
  const std::vector<std::string> actions = {"walk", "march", "wave", "squat"};
  test::make_eval_corpus(dir.path / "a.db", actions);
  const std::vector<std::string> methods = {"identity", "core+nofoot", "windowed+win=1.0+nofoot"};
  // The rule's pairs: two families in one split (three families, two splits).
  const auto rule = run(dir.path / "a.db", {"identity"}, {});
  REQUIRE(!rule.pairs.empty());
  for (const auto& [x, y] : rule.pairs) CHECK(rule.split.at(x == "march" || x == "walk" ? "gait" : x) == rule.split.at(y == "march" || y == "walk" ? "gait" : y));
  const auto pair = rule.pairs.front();
  const auto ra = run(dir.path / "a.db", methods, {pair});
  auto family = [](const std::string& a) { return a == "walk" || a == "march" ? std::string("gait") : a; };
  const std::string f1 = family(pair.first), f2 = family(pair.second);
  MESSAGE("the rule's pair: " << pair.first << " > " << pair.second);
  // b: every hidden clip of the pair perturbed (the styled clips of both families).
  test::make_eval_corpus(dir.path / "b.db", actions, [&](const std::string& a, const std::string& s) {
    return (family(a) == f1 || family(a) == f2) && s != "neutral";
  });
  // c, the control: the styled clips of the third family, visible sources, perturbed.
  test::make_eval_corpus(dir.path / "c.db", actions, [&](const std::string& a, const std::string& s) {
    return family(a) != f1 && family(a) != f2 && s != "neutral";
  });
  const auto rb = run(dir.path / "b.db", methods, {pair});
  const auto rc = run(dir.path / "c.db", methods, {pair});
  const int styles = static_cast<int>(motion::procedural_styles().size());
  REQUIRE(ra.items.size() == static_cast<std::size_t>(styles * 3));
  REQUIRE(rb.items.size() == ra.items.size());
  REQUIRE(ra.truths.size() == static_cast<std::size_t>(styles));
  int core_hits = 0, identity_hits = 0, truth_moved = 0;
  double core_ratio = 0;
  for (std::size_t i = 0; i < ra.items.size(); ++i) {
    const auto& x = ra.items[i];
    CAPTURE(x.style + " " + x.method);
    CHECK(x.output_digest == rb.items[i].output_digest);  // the hidden clips changed, the output did not
    if (x.method != "identity") CHECK(x.output_digest != rc.items[i].output_digest);
    for (int s = 0; s < 2; ++s) {
      CHECK(x.frames[s] > 30);
      // Nor did the judges: every verdict's margin is the same (a judge trained on a
      // hidden clip would move it), while the control's visible change moves them.
      for (const auto& [judge, v] : x.segment[s].verdict) CHECK(v.margin == rb.items[i].segment[s].verdict.at(judge).margin);
      const bool h = x.segment[s].verdict.at("ridge").predicted == x.style;
      if (x.method == "identity") identity_hits += h;
      if (x.method == "core+nofoot") {
        core_hits += h;
        core_ratio += x.segment[s].distance_ratio / (2 * styles);
      }
    }
  }
  int identity_margin_moved = 0;
  for (std::size_t i = 0; i < ra.items.size(); ++i)
    if (ra.items[i].method == "identity")
      identity_margin_moved += ra.items[i].segment[0].verdict.at("ridge").margin != rc.items[i].segment[0].verdict.at("ridge").margin;
  CHECK(identity_margin_moved == styles);  // the control's judges did change
  for (std::size_t t = 0; t < ra.truths.size(); ++t)
    truth_moved += ra.truths[t].verdict[0].at("ridge").margin != rb.truths[t].verdict[0].at("ridge").margin;
  MESSAGE("procedural " << pair.first << " > " << pair.second << ": core " << core_hits << ", identity " << identity_hits << " of " << 2 * styles << " segments");
  MESSAGE("core's mean distance ratio to the truth's segments: " << core_ratio);
  // The procedural styles are exact operators, so core moves both segments toward the
  // truth (identity: 1); recognition on 6 segments is too few to compare.
  CHECK(core_ratio < 0.9);
  CHECK(truth_moved == styles);  // the truth is read from the hidden clips

  // The report: both tables and the pair.
  REQUIRE(eval::write_heterogeneous_report(ra, (dir.path / "r").string()).ok());
  const std::string md = test::slurp(dir.path / "r" / "heterogeneous.md");
  CHECK(md.find(pair.first + " → " + pair.second) != std::string::npos);
  CHECK(md.find("| core+nofoot |") != std::string::npos);
  const auto j = nlohmann::json::parse(test::slurp(dir.path / "r" / "heterogeneous.json"));
  CHECK(j["items"].size() == ra.items.size());

  // The reference told where the join is: every method but identity gets a second row,
  // its two clips stylized apart, which is not the joined clip's output.
  {
    auto cs = corpus::Corpus::open((dir.path / "a.db").string(), corpus::OpenMode::read_only);
    REQUIRE(cs.ok());
    eval::HeterogeneousOptions o;
    o.families = "gait=walk+march";
    o.pairs = {pair};
    o.segment_reference = true;
    for (const auto& m : methods) o.methods.push_back(*eval::parse_method_spec(m));
    auto rep = eval::run_heterogeneous(*cs, o);
    REQUIRE(rep.ok());
    CHECK(rep->items.size() == static_cast<std::size_t>(styles * 5));
    std::map<std::string, std::string> digest;
    for (const auto& it : rep->items) digest[it.style + "/" + it.method] = it.output_digest;
    int apart = 0;
    double apart_ratio = 0;
    for (const auto& it : rep->items) {
      if (it.method.find(eval::kApartSuffix) == std::string::npos) continue;
      ++apart;
      const std::string joined = it.method.substr(0, it.method.size() - std::string(eval::kApartSuffix).size());
      CHECK(it.output_digest != digest.at(it.style + "/" + joined));
      if (joined == "core+nofoot") apart_ratio += (it.segment[0].distance_ratio + it.segment[1].distance_ratio) / (2 * styles);
    }
    CHECK(apart == 2 * styles);
    MESSAGE("core+nofoot, each action apart: mean distance ratio " << apart_ratio);
    CHECK(apart_ratio < 0.9);
  }

  // Refused: a pair inside one family, and an unknown action.
  auto c = corpus::Corpus::open((dir.path / "a.db").string(), corpus::OpenMode::read_only);
  REQUIRE(c.ok());
  eval::HeterogeneousOptions o;
  o.families = "gait=walk+march";
  o.methods.push_back(*eval::parse_method_spec("core"));
  o.pairs = {{"walk", "march"}};
  auto same = eval::run_heterogeneous(*c, o);
  REQUIRE(!same.ok());
  CHECK(same.error().message.find("family 'gait'") != std::string::npos);
  o.pairs = {{"walk", "fly"}};
  CHECK(!eval::run_heterogeneous(*c, o).ok());
  // A pair across the dev/test split: the families' splits come from the run above.
  std::vector<std::string> fams = {"gait", "wave", "squat"};
  const std::map<std::string, std::string> first_of = {{"gait", "walk"}, {"wave", "wave"}, {"squat", "squat"}};
  bool crossed = false;
  for (const auto& f : fams)
    for (const auto& g : fams)
      if (f < g && ra.split.at(f) != ra.split.at(g) && !crossed) {
        crossed = true;
        o.pairs = {{first_of.at(f), first_of.at(g)}};
        auto across = eval::run_heterogeneous(*c, o);
        REQUIRE(!across.ok());
        CHECK(across.error().message.find("split") != std::string::npos);
      }
  CHECK(crossed);
}

TEST_CASE("heterogeneous (Bandai): eval --heterogeneous scores both segments of a joined pair, and refuses bad options") {
  const test::TempDir tmp("hetero-bandai");
  const auto data = test::bandai_dir();
  if (!data) return;
  const fs::path db = tmp.path / "c.db", out = tmp.path / "r";
  const test::CliRun imp = test::run_cli({"import", db.string(), data->string(), "--neutral", "normal"}, tmp.path / "log");
  REQUIRE_MESSAGE(imp.code == 0, imp.err);
  const test::CliRun ev = test::run_cli({"eval", db.string(), "--heterogeneous", "--pairs", "bow>dash,run>walk", "--methods",
                                         "identity,core,windowed", "--report", out.string()},
                                        tmp.path / "eval");
  REQUIRE_MESSAGE(ev.code == 0, ev.err);
  MESSAGE(ev.out);
  const auto j = nlohmann::json::parse(test::slurp(out / "heterogeneous.json"));
  CHECK(j["items"].size() == 2 * 14 * 3);
  CHECK(j["summary"]["test"]["items"] == 14);
  CHECK(j["summary"]["dev"]["items"] == 14);
  const auto& m = j["summary"]["test"]["methods"];
  CHECK(m["identity"]["recognition"]["ridge"]["first"].get<double>() < m["core"]["recognition"]["ridge"]["first"].get<double>());
  // Segments: each cell's longest neutral take less the 0.2 s (6-frame) overlap. walk has
  // takes of 195 and 31 frames, run one of 24, bow 138, dash 20.
  for (const auto& it : j["items"]) {
    CAPTURE(it["first"].get<std::string>());
    const auto frames = it["frames"].get<std::array<int, 2>>();
    if (it["first"] == "bow") CHECK(frames == std::array<int, 2>{132, 14});
    if (it["first"] == "run") CHECK(frames == std::array<int, 2>{18, 189});
    CHECK(std::isfinite(it["jerk"].get<double>()));
  }
  // Usage errors.
  for (const std::vector<std::string>& bad :
       {std::vector<std::string>{"--pairs", "bow"}, {"--pairs", "walk>walk-left"}, {"--downstream"}, {"--pairs", "bow>fly"},
        {"--protocol", "cell"}, {"--crossfade", "-1"}}) {
    std::vector<std::string> args = {"eval", db.string(), "--heterogeneous", "--report", out.string()};
    args.insert(args.end(), bad.begin(), bad.end());
    CAPTURE(bad.back());
    CHECK(test::run_cli(args, tmp.path / "eval").code == 2);
  }
  CHECK(test::run_cli({"eval", db.string(), "--pairs", "bow>dash", "--report", out.string()}, tmp.path / "eval").code == 2);
}
