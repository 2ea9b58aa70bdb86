// Evaluation metrics on cases with known answers, the classifier on a separable set,
// and the leave-one-cell-out harness end to end on the procedural corpus.
#include <doctest/doctest.h>

#include <random>

#include "stylefill/eval/classifier.hpp"
#include "stylefill/eval/features.hpp"
#include "stylefill/eval/loo.hpp"
#include "stylefill/eval/metrics.hpp"
#include "stylefill/eval/report.hpp"
#include "stylefill/motion/procedural.hpp"
#include "stylefill/corpus/corpus.hpp"
#include "support.hpp"

using namespace stylefill;
namespace fs = std::filesystem;

namespace {
motion::Animation walk(double seconds = 3.0) { return *motion::procedural_action("walk", seconds, 30, 1); }

// Every frame repeated `times` times: the same motion, slowed down.
motion::Animation slowed(const motion::Animation& a, int times) {
  motion::Animation s = a;
  s.frame_count = a.frame_count * times;
  s.values.resize(static_cast<std::size_t>(a.skeleton->channel_count()) * s.frame_count);
  for (int c = 0; c < a.skeleton->channel_count(); ++c)
    for (int f = 0; f < s.frame_count; ++f) s.channel(c)[f] = a.at(c, f / times);
  return s;
}
}  // namespace

TEST_CASE("eval metrics: DTW error of a time-warped copy is 0, of another motion is not") {
  const auto a = walk();
  const auto e = eval::dtw_joint_error(slowed(a, 2), a);
  CHECK(e.mean < 1e-12);
  const auto other = *motion::procedural_action("squat", 3.0, 30, 1);
  CHECK(eval::dtw_joint_error(other, a).mean > 1.0);
}

TEST_CASE("eval metrics: NPSS of identical clips is 1 and drops for a different motion") {
  const auto a = walk();
  auto m = motion::decompose(a);
  REQUIRE(m.ok());
  CHECK(eval::npss(*m, *m) == doctest::Approx(1.0));
  auto w = motion::decompose(*motion::procedural_action("wave", 3.0, 30, 1), {}, m->reference);
  REQUIRE(w.ok());
  CHECK(eval::npss(*w, *m) < 0.95);
}

TEST_CASE("eval metrics: jerk, bone lengths and NaN count on known clips") {
  const auto a = walk();
  CHECK(eval::bone_length_deviation(a, a) < 1e-12);
  CHECK(eval::non_finite_count(a) == 0);
  // A still clip has no jerk; the walk has some.
  motion::Animation still = a;
  for (int c = 0; c < still.skeleton->channel_count(); ++c)
    for (int f = 0; f < still.frame_count; ++f) still.channel(c)[f] = a.at(c, 0);
  CHECK(eval::jerk(still) < 1e-9);
  CHECK(eval::jerk(a) > 0.0);
  motion::Animation bad = a;
  bad.values[5] = std::nan("");
  CHECK(eval::non_finite_count(bad) == 1);
}

TEST_CASE("eval: the classifier is perfect on a separable set and its features ignore path and heading") {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.1);
  std::vector<Eigen::VectorXd> x;
  std::vector<std::string> y;
  const char* names[] = {"a", "b", "c"};
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i < 20; ++i) {
      Eigen::VectorXd v(5);
      for (int k = 0; k < 5; ++k) v[k] = noise(rng) + (k == c ? 3.0 : 0.0);
      x.push_back(v);
      y.push_back(names[c]);
    }
  const auto clf = eval::StyleClassifier::train(x, y);
  for (std::size_t i = 0; i < x.size(); ++i) CHECK(clf.predict(x[i]) == y[i]);
  // Features: the same walk elsewhere, facing another way, is the same clip. With the
  // root's Z and X rotations at 0, adding 90 degrees to its Y rotation and turning the
  // path with it is an exact change of heading.
  auto a = walk();
  for (int f = 0; f < a.frame_count; ++f) a.channel(3)[f] = a.channel(4)[f] = 0.0;
  motion::Animation turned = a;
  for (int f = 0; f < a.frame_count; ++f) {
    turned.channel(5)[f] += 90.0;
    turned.channel(0)[f] = a.at(2, f) + 500.0;  // (x, z) -> (z, -x), shifted
    turned.channel(2)[f] = -a.at(0, f);
  }
  const Eigen::VectorXd fa = eval::clip_features(a), ft = eval::clip_features(turned);
  CHECK((fa - ft).norm() < 1e-6 * fa.norm());
}

TEST_CASE("eval: leave-one-cell-out on the procedural corpus writes a complete report") {
  test::TempDir dir("eval-proc");
  const auto db = dir.path / "c.db";
  {
    auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::create);
    REQUIRE(c.ok());
    REQUIRE(c->set_neutral_style("neutral", false).ok());
    std::vector<motion::Animation> anims;
    std::vector<corpus::ClipLabels> labels;
    for (const std::string action : {"walk", "march", "wave", "squat"}) {
      anims.push_back(*motion::procedural_action(action, 3.0, 30, 1));
      labels.push_back({action + "_neutral", action, "neutral", "001"});
      for (const auto& st : motion::procedural_styles()) {
        // The same take styled: the style is then exactly the operator, a known answer.
        anims.push_back(*motion::apply_style(*motion::procedural_action(action, 3.0, 30, 1), st));
        labels.push_back({action + "_" + st.name, action, st.name, "001"});
      }
    }
    std::vector<corpus::NewClip> clips;
    for (std::size_t i = 0; i < anims.size(); ++i) clips.push_back({&anims[i], labels[i], corpus::Origin::captured, "", {}, {}});
    REQUIRE(c->insert_clips(clips).ok());
  }
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(c.ok());
  eval::EvalOptions o;
  // Procedural feet slide by construction (sinusoids, no contacts), so foot cleanup would
  // rewrite the legs; the transfer itself is what this test measures.
  for (const char* m : {"identity", "core+nofoot", "windowed+win=1.0+nofoot"}) o.methods.push_back(*eval::parse_method_spec(m));
  o.restricted_k = {1};
  auto rep = eval::run_eval(*c, o);
  REQUIRE_MESSAGE(rep.ok(), rep.error().to_string());
  const auto sum = eval::summarize(*rep);
  REQUIRE(sum.size() == 3);
  CHECK(sum[0].cells == 12);  // 4 actions x 3 styles
  CHECK(sum[0].recognition_identity == 0.0);
  // Styles here are exact operators shared by all actions: real clips are recognised,
  // and the transfer moves toward the real style.
  CHECK(sum[0].recognition_real > 0.5);
  CHECK(sum[1].recognition >= 0.5 * sum[0].recognition_real);
  CHECK(sum[1].distance_ratio_median < 1.0);
  CHECK(sum[1].root_deviation == 0.0);
  CHECK(sum[1].bone_deviation < 1e-9);
  CHECK(sum[1].non_finite == 0);
  REQUIRE(eval::write_report(*rep, (dir.path / "report").string()).ok());
  for (const char* f : {"eval.json", "index.md", "recognition.svg"}) CHECK(fs::exists(dir.path / "report" / f));
  CHECK(!eval::parse_method_spec("core+bogus").ok());
  CHECK(!eval::parse_method_spec("fancy").ok());
}
