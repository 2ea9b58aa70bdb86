// The evaluation's instrument: the action centre the judges read against, the ridge
// weight chosen by cross-validation, the content judge, the copy control, the foot
// measures, and (Bandai) the judges' recognition of real held-out clips.
#include <doctest/doctest.h>

#include <Eigen/Cholesky>
#include <random>
#include <set>

#include "stylefill/eval/centre.hpp"
#include "stylefill/eval/classifier.hpp"
#include "stylefill/eval/content_judge.hpp"
#include "stylefill/eval/features.hpp"
#include "stylefill/eval/loo.hpp"
#include "stylefill/eval/metrics.hpp"
#include "stylefill/eval/report.hpp"
#include "stylefill/motion/fk.hpp"
#include "stylefill/motion/procedural.hpp"
#include "cli_support.hpp"
#include "eval_support.hpp"
#include "support.hpp"

using namespace stylefill;
namespace fs = std::filesystem;

TEST_CASE("judges: the action centre weighs styles alike whatever their takes, and cancels the action's content") {
  const Eigen::Vector3d walk(10, 0, 0), wave(0, 20, 0);
  const Eigen::Vector3d angry(1, 2, 3), old(-3, 1, 0), sad(0, -1, 2);
  // walk has three takes of angry; a plain mean would lean toward angry.
  const std::vector<Eigen::VectorXd> xw = {walk + angry, walk + angry, walk + angry, walk + old, walk + sad};
  const std::vector<std::string> sw = {"angry", "angry", "angry", "old", "sad"};
  const std::vector<Eigen::VectorXd> xv = {wave + angry, wave + old, wave + sad};
  const std::vector<std::string> sv = {"angry", "old", "sad"};
  const Eigen::VectorXd cw = eval::action_centre(xw, sw), cv = eval::action_centre(xv, sv);
  CHECK((cw - (walk + (angry + old + sad) / 3)).norm() < 1e-12);
  // Centred, the same style reads the same in both actions.
  CHECK((xw[0] - cw - (xv[0] - cv)).norm() < 1e-12);
  CHECK((xw[3] - cw - (xv[1] - cv)).norm() < 1e-12);
  // A constant offset of the whole set (a fill that adds one change to every style) cancels.
  std::vector<Eigen::VectorXd> shifted = xv;
  for (auto& v : shifted) v += Eigen::Vector3d(5, 5, 5);
  CHECK((shifted[2] - eval::action_centre(shifted, sv) - (xv[2] - cv)).norm() < 1e-12);
}

namespace {
// Leave-one-group-out accuracy of primal ridge (standardised once on all of x, bias
// unpenalised), written out plainly: what choose_ridge must agree with.
int brute_force_hits(const std::vector<Eigen::VectorXd>& x, const std::vector<std::string>& y,
                     const std::vector<std::string>& g, double lambda) {
  const auto whole = eval::StyleClassifier::train(x, y, 0.1);
  const auto& classes = whole.classes();
  const int d = static_cast<int>(x.front().size());
  int hits = 0;
  for (const std::string& held : std::set<std::string>(g.begin(), g.end())) {
    std::vector<int> tr;
    for (std::size_t i = 0; i < x.size(); ++i)
      if (g[i] != held) tr.push_back(static_cast<int>(i));
    const int n = static_cast<int>(tr.size());
    Eigen::MatrixXd X(n, d + 1), Y = Eigen::MatrixXd::Constant(n, static_cast<Eigen::Index>(classes.size()), -1.0);
    for (int r = 0; r < n; ++r) {
      X.row(r).head(d) = whole.standardize(x[tr[r]]).transpose();
      X(r, d) = 1.0;
      Y(r, std::lower_bound(classes.begin(), classes.end(), y[tr[r]]) - classes.begin()) = 1.0;
    }
    Eigen::MatrixXd A = X.transpose() * X;
    A.diagonal().head(d).array() += lambda * n;
    const Eigen::MatrixXd W = A.ldlt().solve(X.transpose() * Y);
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (g[i] != held) continue;
      Eigen::VectorXd z(d + 1);
      z.head(d) = whole.standardize(x[i]);
      z[d] = 1.0;
      Eigen::Index best = 0;
      (W.transpose() * z).maxCoeff(&best);
      hits += classes[best] == y[i];
    }
  }
  return hits;
}
}  // namespace

TEST_CASE("judges: the ridge weight is the grid value of best leave-one-group-out accuracy (ties: the larger)") {
  const std::vector<double> grid = {0.001, 0.01, 0.1, 1.0, 10.0, 100.0};
  int nontrivial = 0;
  for (unsigned seed = 1; seed <= 12; ++seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0, 1);
    std::vector<Eigen::VectorXd> x;
    std::vector<std::string> y, g;
    // 6 groups x 3 classes x 2 samples, 12 features: few samples, so the weight matters.
    for (int grp = 0; grp < 6; ++grp)
      for (int c = 0; c < 3; ++c)
        for (int t = 0; t < 2; ++t) {
          Eigen::VectorXd v(12);
          for (int k = 0; k < 12; ++k) v[k] = noise(rng) + (k == c ? 1.2 : 0.0) + (k == 5 ? 2.0 * grp : 0.0);
          x.push_back(v);
          y.push_back(std::string(1, static_cast<char>('a' + c)));
          g.push_back("g" + std::to_string(grp));
        }
    std::vector<int> hits;
    for (double l : grid) hits.push_back(brute_force_hits(x, y, g, l));
    std::size_t best = 0;
    for (std::size_t k = 1; k < grid.size(); ++k)
      if (hits[k] >= hits[best]) best = k;
    nontrivial += best != grid.size() - 1;
    CAPTURE(seed);
    CHECK(eval::StyleClassifier::choose_ridge(x, y, g, grid, -1.0) == grid[best]);
  }
  CHECK(nontrivial > 0);  // the largest weight does not always win
  // One group: nothing to cross-validate, the fallback.
  const std::vector<Eigen::VectorXd> x = {Eigen::Vector2d(0, 1), Eigen::Vector2d(1, 0)};
  CHECK(eval::StyleClassifier::choose_ridge(x, {"a", "b"}, {"g", "g"}, grid, 0.25) == 0.25);
}

TEST_CASE("judges: the content judge reads neutral and styled clips as their action, a copy of another's as that one") {
  const std::vector<std::string> actions = {"walk", "march", "wave", "squat"};
  std::vector<Eigen::VectorXd> neutral, styled;
  std::vector<std::string> na, sa;
  for (const auto& a : actions) {
    neutral.push_back(eval::clip_features(*motion::procedural_action(a, 3.0, 30, 1)));
    na.push_back(a);
    if (a == "wave") continue;  // the held-out action: its styled clips train nothing
    for (const auto& st : motion::procedural_styles()) {
      styled.push_back(eval::clip_features(*motion::apply_style(*motion::procedural_action(a, 3.0, 30, 1), st)));
      sa.push_back(a);
    }
  }
  const auto judge = eval::ContentJudge::train(neutral, na, styled, sa);
  for (std::size_t i = 0; i < neutral.size(); ++i) CHECK(judge.action(neutral[i]) == na[i]);
  for (const auto& st : motion::procedural_styles()) {
    CAPTURE(st.name);
    const auto wave = eval::clip_features(*motion::apply_style(*motion::procedural_action("wave", 3.0, 30, 2), st));
    CHECK(judge.action(wave) == "wave");
  }
  // The copy control's clip, a real styled clip of another action (march angry, which
  // the judge did not train on), reads as that action.
  const auto copy = eval::clip_features(*motion::apply_style(*motion::procedural_action("march", 3.0, 30, 2),
                                                             motion::procedural_styles().back()));
  CHECK(judge.action(copy) == "march");
}

namespace {
// Standing on the procedural skeleton, then the whole body slides along x at `speed`
// cm/s (feet on the floor throughout) and, from frame `lift`, the root rises `up` cm.
motion::Animation sliding(double speed, int lift = 1000, double up = 0) {
  motion::Animation a;
  a.skeleton = motion::procedural_skeleton();
  a.frame_time = 1.0 / 30;
  a.frame_count = 60;
  a.values.assign(static_cast<std::size_t>(a.skeleton->channel_count()) * a.frame_count, 0.0);
  for (int f = 0; f < a.frame_count; ++f) {
    a.channel(0)[f] = speed * f * a.frame_time;
    a.channel(1)[f] = 93.0 + (f >= lift ? up : 0.0);
  }
  return a;
}
}  // namespace

TEST_CASE("judges: low-foot speed reads the output's own low frames, hover the lift over the input's contacts") {
  const auto still = sliding(0);
  const double H = motion::skeleton_height(still);
  CHECK(eval::low_foot_speed(still) == 0.0);
  const auto slide = sliding(30);
  CHECK(eval::low_foot_speed(slide) == doctest::Approx(30 / H).epsilon(1e-9));
  // Half the clip the feet are 20 cm up, far above 3% of the height: only the low half counts.
  const auto half = sliding(30, 30, 20);
  CHECK(eval::low_foot_speed(half) == doctest::Approx(30 / H).epsilon(1e-9));
  // A slide traded for a hover: the output floats 2 cm over the input's planted feet.
  motion::Animation floated = still;
  for (int f = 0; f < floated.frame_count; ++f) floated.channel(1)[f] += 2.0;
  CHECK(eval::planted_foot_height(floated, still) == doctest::Approx(2.0 / H).epsilon(1e-9));
  CHECK(eval::planted_foot_height(still, still) == 0.0);
}

TEST_CASE("judges: the copy control is recognized as its style and fails the content judge, the transfer keeps its action") {
  test::TempDir dir("judges-copy");
  const auto db = dir.path / "c.db";
  test::make_eval_corpus(db, {"walk", "march", "wave", "squat"});
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(c.ok());
  eval::EvalOptions o;
  for (const char* m : {"identity", "copy", "core+nofoot"}) o.methods.push_back(*eval::parse_method_spec(m));
  o.protocols = {eval::Protocol::action};
  auto rep = eval::run_eval(*c, o);
  REQUIRE_MESSAGE(rep.ok(), rep.error().to_string());
  const auto sum = eval::summarize(*rep, {eval::Protocol::action, std::nullopt, 0, "ridge"});
  REQUIRE(sum.size() == 3);
  CHECK(sum[0].content_identity == 1.0);
  CHECK(sum[0].keeps_action);
  CHECK(sum[1].recognition >= sum[0].recognition_real);  // the style judges reward a copy
  CHECK(sum[1].content < 0.5);
  CHECK(!sum[1].keeps_action);
  CHECK(sum[2].keeps_action);
  CHECK(sum[2].recognition > sum[0].recognition);
  // Every fold chose its ridge weights from the grid.
  for (const auto& f : rep->folds)
    for (std::size_t j = 0; j < f.ridge_weights.size(); ++j)
      if (eval::judges()[j].kind == eval::JudgeKind::ridge) {
        const auto& g = eval::ridge_grid();
        CHECK(std::find(g.begin(), g.end(), f.ridge_weights[j]) != g.end());
      }
  CHECK(!eval::parse_method_spec("copy+nofoot").ok());
  // With disjoint judges the style judges train on half the actions, but every action's
  // neutral clips stay the content judge's prototypes: the input still reads as itself.
  o.disjoint_judges = true;
  auto half = eval::run_eval(*c, o);
  REQUIRE_MESSAGE(half.ok(), half.error().to_string());
  const auto hs = eval::summarize(*half, {eval::Protocol::action, std::nullopt, 0, "ridge"});
  REQUIRE(hs.size() == 3);
  CHECK(hs[0].content_identity == 1.0);
  CHECK(!hs[1].keeps_action);
}

TEST_CASE("judges: a fold whose disjoint judge half has no styled clip is refused by name, not trained on nothing") {
  test::TempDir dir("judges-empty-half");
  const auto db = dir.path / "c.db";
  test::make_eval_corpus(db, {"walk", "wave", "squat"});
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(c.ok());
  eval::EvalOptions o;
  o.methods = {*eval::parse_method_spec("identity")};
  o.protocols = {eval::Protocol::family};
  o.disjoint_judges = true;
  // Family folds leave one judge half without a styled clip: refused by the fold's name.
  auto rep = eval::run_eval(*c, o);
  REQUIRE(!rep.ok());
  CHECK(rep.error().code == ErrorCode::usage);
  CHECK_MESSAGE(rep.error().message.find("judge half") != std::string::npos, rep.error().message);
  CHECK_MESSAGE(rep.error().message.find("no styled clip is left to train the style judges on") != std::string::npos,
                rep.error().message);
  o.disjoint_judges = false;  // the same folds with judges on every visible action
  CHECK(eval::run_eval(*c, o).ok());
}

TEST_CASE("judges (Bandai): real held-out clips are recognized above the bar on test, copy fails the content judge, core keeps its action on test") {
  const test::TempDir tmp("judges-bandai");
  const auto data = test::bandai_dir();
  if (!data) return;
  const fs::path db = tmp.path / "c.db", out = tmp.path / "r";
  const test::CliRun imp = test::run_cli({"import", db.string(), data->string(), "--neutral", "normal"}, tmp.path / "log");
  REQUIRE_MESSAGE(imp.code == 0, imp.err);
  const test::CliRun ev = test::run_cli({"eval", db.string(), "--methods", "identity,copy,core", "--protocol", "action,family",
                                         "--report", out.string()},
                                        tmp.path / "eval");
  REQUIRE_MESSAGE(ev.code == 0, ev.err);
  MESSAGE(ev.out);
  const auto& bar = test::tolerances()["judges"];
  const auto j = nlohmann::json::parse(test::slurp(out / "eval.json"));
  auto summary = [&](const std::string& protocol, const std::string& split, const std::string& method) {
    for (const auto& s : j["summary"])
      if (s["protocol"] == protocol && s["split"] == split && s["method"] == method && s["restricted_k"] == 0) return s;
    FAIL("no summary for " << protocol << " " << split << " " << method);
    return nlohmann::json();
  };
  for (const std::string protocol : {"action", "family"}) {
    CAPTURE(protocol);
    const auto id = summary(protocol, "test", "identity");
    CHECK(id["recognition_real"].get<double>() >= bar["real_" + protocol + "_test_min"].get<double>());
    CHECK(id["recognition"].get<double>() < 0.1);  // chance: 1/14
    for (const std::string split : {"test", "dev"}) {
      const auto copy = summary(protocol, split, "copy"), core = summary(protocol, split, "core");
      CAPTURE(split);
      CHECK(!copy["keeps_action"].get<bool>());
      CHECK(copy["content"].get<double>() < bar["content_keep"].get<double>() * copy["content_identity"].get<double>());
      // Core keeps its action on test; on the walk family (dev) strong styles move 10 of
      // 84 fills off their action, which the floor holds (measured 0.881).
      if (split == "test") CHECK(core["keeps_action"].get<bool>());
      CHECK(core["content"].get<double>() >= bar["core_content_min"].get<double>());
    }
  }
}
