// Evaluation metrics on cases with known answers, the classifier on a separable set,
// and the leave-one-cell-out harness end to end on the procedural corpus.
#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <random>

#include "stylefill/eval/classifier.hpp"
#include "stylefill/eval/features.hpp"
#include "stylefill/eval/loo.hpp"
#include "stylefill/eval/metrics.hpp"
#include "stylefill/eval/report.hpp"
#include "stylefill/motion/procedural.hpp"
#include "stylefill/corpus/corpus.hpp"
#include "eval_support.hpp"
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

namespace {

eval::EvalReport evaluate(const fs::path& db, const std::vector<std::string>& methods, std::vector<eval::Protocol> protocols,
                          const std::string& families = "") {
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(c.ok());
  eval::EvalOptions o;
  for (const auto& m : methods) o.methods.push_back(*eval::parse_method_spec(m));
  o.protocols = std::move(protocols);
  o.families = families;
  auto rep = eval::run_eval(*c, o);
  REQUIRE_MESSAGE(rep.ok(), rep.error().to_string());
  return std::move(rep).value();
}
}  // namespace

TEST_CASE("eval protocol: families, the split rule and what each fold hides") {
  CHECK(eval::default_family("walk-left") == "walk");
  CHECK(eval::default_family("bow") == "bow");
  const std::vector<std::string> actions = {"bow", "bye", "byebye", "walk", "walk-back"};
  auto f = eval::make_families(actions, "");
  REQUIRE(f.ok());
  CHECK(f->at("walk-back") == "walk");
  CHECK(f->at("byebye") == "byebye");
  f = eval::make_families(actions, "greet=bye+byebye");
  REQUIRE(f.ok());
  CHECK(f->at("bye") == "greet");
  CHECK(f->at("byebye") == "greet");
  CHECK(!eval::make_families(actions, "greet=bye+nope").ok());
  CHECK(!eval::make_families(actions, "a=bye;b=bye").ok());
  CHECK(!eval::make_families(actions, "bye").ok());
  // The split: balanced by cell count, a pure function of names and counts.
  const std::map<std::string, int> counts = {{"bow", 14}, {"bye", 14}, {"byebye", 14}, {"dash", 14},
                                             {"guide", 14}, {"run", 14}, {"walk", 56}};
  const auto split = eval::assign_split(counts);
  int dev = 0, test = 0;
  for (const auto& [fam, s] : split) (s == eval::Split::dev ? dev : test) += counts.at(fam);
  CHECK(dev == 70);
  CHECK(test == 70);
  CHECK(split.at("walk") == eval::Split::dev);  // the documented Bandai-1 split
  CHECK(split.at("run") == eval::Split::dev);
  CHECK(split.at("bow") == eval::Split::test);
  CHECK(eval::assign_split(counts) == split);
  // Folds.
  const std::vector<std::pair<std::string, std::string>> cells = {
      {"walk", "angry"}, {"walk", "old"}, {"walk-back", "angry"}, {"bow", "angry"}};
  const eval::Families fam = *eval::make_families(actions, "");
  const auto cell_folds = eval::make_folds(eval::Protocol::cell, cells, fam);
  REQUIRE(cell_folds.size() == 4);
  CHECK(cell_folds[0].hides("walk", "angry", "neutral"));
  CHECK(!cell_folds[0].hides("walk", "old", "neutral"));
  CHECK(cell_folds[0].judge_may_see("walk", "old", "neutral"));
  const auto action_folds = eval::make_folds(eval::Protocol::action, cells, fam);
  REQUIRE(action_folds.size() == 3);
  CHECK(action_folds[0].cells.size() == 2);
  CHECK(action_folds[0].hides("walk", "happy", "neutral"));  // unscored styles are hidden too
  CHECK(!action_folds[0].hides("walk", "neutral", "neutral"));
  CHECK(!action_folds[0].hides("walk-back", "angry", "neutral"));
  CHECK(!action_folds[0].judge_may_see("walk", "neutral", "neutral"));
  const auto family_folds = eval::make_folds(eval::Protocol::family, cells, fam);
  REQUIRE(family_folds.size() == 2);
  CHECK(family_folds[0].name == "walk");
  CHECK(family_folds[0].cells.size() == 3);
  CHECK(family_folds[0].hides("walk-back", "old", "neutral"));
  CHECK(!family_folds[0].judge_may_see("walk-back", "neutral", "neutral"));
  CHECK(family_folds[0].judge_may_see("bow", "angry", "neutral"));
  CHECK(!eval::parse_protocol("leave-one-out").ok());
}

TEST_CASE("eval: held-out clips reach nothing (perturbing them changes no synthesized clip, judge or reference)") {
  test::TempDir dir("eval-leak");
  const std::vector<std::string> actions = {"walk", "march", "wave", "squat"};
  // "march" goes with "walk": the family fold hides both actions' styled clips.
  const std::string families = "gait=walk+march";
  test::make_eval_corpus(dir.path / "a.db", actions);
  test::make_eval_corpus(dir.path / "b.db", actions, [](const std::string& a, const std::string& s) {
    return (a == "walk" || a == "march") && s != "neutral";
  });
  // Control: a perturbed visible clip (a source of the gait fold) must change its output.
  test::make_eval_corpus(dir.path / "c.db", actions, [](const std::string& a, const std::string& s) {
    return a == "wave" && s != "neutral";
  });
  const std::vector<std::string> methods = {"core+nofoot", "windowed+win=1.0+nofoot"};
  const auto a = evaluate(dir.path / "a.db", methods, {eval::Protocol::family}, families);
  const auto b = evaluate(dir.path / "b.db", methods, {eval::Protocol::family}, families);
  const auto c = evaluate(dir.path / "c.db", methods, {eval::Protocol::family}, families);
  REQUIRE(a.rows.size() == b.rows.size());
  REQUIRE(a.rows.size() == c.rows.size());
  const auto gait = std::find_if(a.folds.begin(), a.folds.end(), [](const auto& f) { return f.name == "gait"; });
  REQUIRE(gait != a.folds.end());
  for (std::size_t i = 0; i < a.folds.size(); ++i) {
    CAPTURE(a.folds[i].name);
    if (a.folds[i].name != "gait") continue;
    CHECK(a.folds[i].hidden_clips == 2 * static_cast<int>(motion::procedural_styles().size()));
    CHECK(a.folds[i].judge_digest == b.folds[i].judge_digest);
    CHECK(a.folds[i].reference_digest == b.folds[i].reference_digest);
    CHECK(a.folds[i].judge_digest != c.folds[i].judge_digest);
    CHECK(a.folds[i].ridge_weights == b.folds[i].ridge_weights);
  }
  int gait_rows = 0, real_changed = 0;
  for (std::size_t i = 0; i < a.rows.size(); ++i) {
    if (a.rows[i].fold != "gait") continue;
    ++gait_rows;
    CAPTURE(a.rows[i].action + ":" + a.rows[i].style + " " + a.rows[i].method);
    CHECK(a.rows[i].synth_digest == b.rows[i].synth_digest);
    CHECK(a.rows[i].synth_digest != c.rows[i].synth_digest);
    // The judges' reading of the fills, their centre included, and the content judge's
    // are the same bits: no hidden clip reached the normalisation.
    REQUIRE(a.rows[i].judges.size() == b.rows[i].judges.size());
    for (std::size_t j = 0; j < a.rows[i].judges.size(); ++j)
      for (std::size_t k = 0; k < a.rows[i].judges[j].synth.size(); ++k)
        CHECK(a.rows[i].judges[j].synth[k].margin == b.rows[i].judges[j].synth[k].margin);
    CHECK(a.rows[i].content_hit == b.rows[i].content_hit);
    // The hidden clips themselves did change: the measurement against them is free to move.
    real_changed += a.rows[i].dtw_error != b.rows[i].dtw_error;
  }
  CHECK(gait_rows == 2 * static_cast<int>(motion::procedural_styles().size()) * 2);
  CHECK(real_changed == gait_rows);
}

TEST_CASE("eval: the procedural corpus under every protocol writes a complete report") {
  test::TempDir dir("eval-proc");
  const auto db = dir.path / "c.db";
  test::make_eval_corpus(db, {"walk", "march", "wave", "squat"});
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(c.ok());
  eval::EvalOptions o;
  // Procedural feet slide by construction (sinusoids, no contacts), so foot cleanup would
  // rewrite the legs; the transfer itself is what this test measures.
  // "core+sel=power+ac=eq5" is the paper's core (one pair, Eq. 5); "core" the default.
  for (const char* m : {"identity", "core+sel=power+ac=eq5+nofoot", "windowed+win=1.0+nofoot", "core+nofoot"})
    o.methods.push_back(*eval::parse_method_spec(m));
  o.protocols = {eval::Protocol::cell, eval::Protocol::action, eval::Protocol::family};
  o.restricted_k = {1};
  auto rep = eval::run_eval(*c, o);
  REQUIRE_MESSAGE(rep.ok(), rep.error().to_string());
  for (eval::Protocol p : o.protocols) {
    CAPTURE(eval::to_string(p));
    const auto sum = eval::summarize(*rep, {p, std::nullopt, 0, "ridge"});
    REQUIRE(sum.size() == 4);
    CHECK(sum[0].cells == 12);  // 4 actions x 3 styles
    // Styles here are exact operators shared by all actions: real clips are recognised,
    // and the transfer moves toward the real style, under every judge.
    CHECK(sum[0].recognition_real > 0.5);
    CHECK(sum[1].recognition >= 0.5 * sum[0].recognition_real);
    CHECK(sum[1].recognition > sum[0].recognition);  // beats the identity baseline
    CHECK(sum[1].distance_ratio_median < 1.0);
    CHECK(sum[1].root_deviation == 0.0);
    CHECK(sum[1].bone_deviation < 1e-9);
    CHECK(sum[1].non_finite == 0);
    // The default (the blend) beats the identity under every judge below.
    CHECK(sum[3].root_deviation == 0.0);
    CHECK(sum[3].non_finite == 0);
    for (const auto& j : eval::judges()) {
      CAPTURE(j.name);
      const auto js = eval::summarize(*rep, {p, std::nullopt, 0, j.name});
      REQUIRE(js.size() == 4);
      // Under the dynamics judge Eq. 5's AC change only ties the identity here (paper's
      // core and the blend alike; 12 cells, action and family protocols).
      for (int m : {1, 3}) {
        if (j.name == "ridge-dynamics") CHECK(js[m].recognition >= js[0].recognition);
        else CHECK(js[m].recognition > js[0].recognition);
      }
    }
  }
  // Every cell is in exactly one split, and both splits are populated.
  int dev = 0, test = 0;
  for (const auto& r : rep->rows)
    if (r.protocol == eval::Protocol::family && r.method == "identity" && r.restricted_k == 0)
      (r.split == eval::Split::dev ? dev : test) += 1;
  CHECK(dev + test == 12);
  CHECK(dev > 0);
  CHECK(test > 0);
  // Skate on the clip's own contacts: for the identity it is the input's (which here,
  // with sinusoidal feet, is not zero); the real clips' are measured the same way.
  const auto fam = eval::summarize(*rep, {eval::Protocol::family, std::nullopt, 0, "ridge"});
  CHECK(fam[0].skate_own == doctest::Approx(fam[0].skate_input).epsilon(1e-12));
  CHECK(fam[0].skate_own > 0);
  // Without cleanup, the output's skate on the input's contacts and on its own are two
  // measures of one sliding clip: both nonzero, and not the same number.
  CHECK(fam[3].skate_own > 0);
  CHECK(fam[3].skate_output > 0);
  CHECK(fam[3].skate_own != fam[3].skate_output);
  CHECK(fam[0].skate_real > 0);
  CHECK(!eval::parse_method_spec("core+nolift")->settings.feet.lift_out_of_reach);
  CHECK(!eval::parse_method_spec("core+rd=0.05").ok());  // no such modifier
  CHECK(!eval::parse_method_spec("core+bw=x").ok());
  REQUIRE(eval::write_report(*rep, (dir.path / "report").string()).ok());
  for (const char* f : {"eval.json", "index.md", "recognition.svg"}) CHECK(fs::exists(dir.path / "report" / f));
  const auto j = nlohmann::json::parse(test::slurp(dir.path / "report" / "eval.json"));
  CHECK(j["rows"][0]["judges"]["knn"]["clips"].size() == static_cast<std::size_t>(j["rows"][0]["synth"].get<int>()));
  CHECK(j["rows"][0].contains("hit"));
  CHECK(j["rows"][0].contains("skate_own"));
  CHECK(!eval::parse_method_spec("core+bogus").ok());
  CHECK(!eval::parse_method_spec("fancy").ok());
  CHECK(!eval::parse_method_spec("windowed+k=4x").ok());
  CHECK(!eval::parse_method_spec("core+bw=0.7.5").ok());
  CHECK(eval::parse_method_spec("windowed+wsel=nearest+wbw=0.5")->settings.window_selection == transfer::WindowSelection::nearest);
  CHECK(eval::parse_method_spec("windowed+wbw=0.5")->settings.window_blend_width == 0.5);
  CHECK(!eval::parse_method_spec("windowed+wsel=closest").ok());
  CHECK(eval::parse_method_spec("default")->settings.selection == transfer::SourceSelection::blend);
}

TEST_CASE("eval report: the sign test's p is exact on small counts and right for counts past 2^-n's underflow") {
  CHECK(eval::sign_test_p(0, 0) == 1.0);
  CHECK(eval::sign_test_p(0, 10) == 2.0 / 1024);                  // 2·C(10,0)/2^10
  CHECK(eval::sign_test_p(2, 8) == 2.0 * (1 + 10 + 45) / 1024);   // 2·(C(10,0)+C(10,1)+C(10,2))/2^10
  CHECK(eval::sign_test_p(8, 2) == eval::sign_test_p(2, 8));
  CHECK(eval::sign_test_p(600, 600) == 1.0);                       // n = 1200: 2^-n is 0 in a double
  // 550 against 650 (n = 1200), against lgamma in long double.
  long double tail = 0;
  for (int i = 0; i <= 550; ++i)
    tail += std::exp(std::lgamma(1201.0L) - std::lgamma(i + 1.0L) - std::lgamma(1201.0L - i) - 1200 * std::log(2.0L));
  CHECK(eval::sign_test_p(550, 650) == doctest::Approx(static_cast<double>(2 * tail)).epsilon(1e-12));
  CHECK(eval::sign_test_p(550, 650) > 0.002);
}
