#include "stylefill/eval/heterogeneous.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <set>

#include "stylefill/base/sha256.hpp"
#include "stylefill/eval/centre.hpp"
#include "stylefill/eval/features.hpp"
#include "stylefill/eval/judge.hpp"
#include "stylefill/eval/metrics.hpp"
#include "stylefill/eval/setup.hpp"
#include "stylefill/motion/fk.hpp"
#include "stylefill/motion/splice.hpp"
#include "stylefill/transfer/foot_plants.hpp"
#include "stylefill/transfer/settings_json.hpp"

namespace stylefill::eval {

std::vector<std::pair<std::string, std::string>> heterogeneous_pairs(
    const std::vector<std::pair<std::string, std::string>>& evaluable, const Families& families,
    const std::map<std::string, Split>& split) {
  std::set<std::string> actions;
  for (const auto& [a, s] : evaluable) actions.insert(a);
  std::vector<std::pair<std::string, std::string>> out;
  for (const std::string& a : actions)
    for (const std::string& b : actions) {
      if (!(a < b)) continue;
      const std::string &fa = families.at(a), &fb = families.at(b);
      if (fa == fb || split.at(fa) != split.at(fb)) continue;
      out.push_back({a, b});
    }
  return out;
}

namespace {

struct PairOutput {
  std::vector<HeterogeneousItem> items;
  std::vector<HeterogeneousTruth> truths;
  std::optional<Error> error;
};

// The captured clip of (action, style) with the most frames (ties: the lowest id), or -1.
int longest_take(const EvalCorpus& ec, const std::string& action, const std::string& style) {
  int best = -1;
  for (std::size_t i = 0; i < ec.captured.size(); ++i) {
    const auto& c = ec.captured[i];
    if (c.record.action != action || c.record.style != style) continue;
    if (best < 0 || c.animation.frame_count > ec.captured[best].animation.frame_count) best = static_cast<int>(i);
  }
  return best;
}

class PairRunner {
 public:
  PairRunner(const EvalCorpus& ec, const HeterogeneousOptions& o, const motion::MotionSettings& motion,
             std::pair<std::string, std::string> pair)
      : ec_(ec), o_(o), motion_(motion), a_(std::move(pair.first)), b_(std::move(pair.second)) {}

  PairOutput run() {
    PairOutput out;
    if (auto st = run_into(out); !st.ok()) out.error = st.take_error();
    return out;
  }

 private:
  // Whether `action` is of either action's family: its styled clips are hidden, and
  // the judges see none of its clips.
  bool in_pair_family(const std::string& action) const {
    const std::string& f = ec_.families.at(action);
    return f == ec_.families.at(a_) || f == ec_.families.at(b_);
  }

  // The two segments of a joined clip whose first part had `first_frames` frames.
  std::array<std::pair<int, int>, 2> segments(int first_frames, int total, int crossfade) const {
    return {std::pair{0, first_frames - crossfade}, std::pair{first_frames, total}};
  }

  std::array<Eigen::VectorXd, 2> segment_features(const motion::Animation& joined, int first_frames, int crossfade) const {
    const auto seg = segments(first_frames, joined.frame_count, crossfade);
    return {ec_.delta(clip_features(motion::slice_frames(joined, seg[0].first, seg[0].second)), a_),
            ec_.delta(clip_features(motion::slice_frames(joined, seg[1].first, seg[1].second)), b_)};
  }

  // The judges: visible styled clips only, none of either family (judge_may_see of the
  // family protocol), each action's centred on its own mean over styles (eval/centre.hpp).
  Result<std::vector<Judge>> train_pair_judges() const {
    JudgeSets sets;
    for (std::size_t i = 0; i < ec_.captured.size(); ++i) {
      const auto& r = ec_.captured[i].record;
      if (r.style == ec_.neutral || in_pair_family(r.action)) continue;
      if (!ec_.neutral_mean.count(r.action)) continue;
      sets.add(r.action, 0, ec_.features[i], r.style);
    }
    if (sets.empty()) return make_error(ErrorCode::usage, "pair " + a_ + ">" + b_ + " leaves no styled clip to train a judge on");
    const int joints = ec_.captured.front().animation.skeleton->joint_count();
    return train_judges(eval::judges(), sets.rows(ec_.families), joints);
  }

  // The styles both actions have real clips of (and --styles names, if given).
  std::vector<std::string> pair_styles() const {
    std::vector<std::string> styles;
    for (const std::string& s : ec_.styles) {
      if (s == ec_.neutral || longest_take(ec_, a_, s) < 0 || longest_take(ec_, b_, s) < 0) continue;
      if (!o_.styles.empty() && std::find(o_.styles.begin(), o_.styles.end(), s) == o_.styles.end()) continue;
      styles.push_back(s);
    }
    return styles;
  }

  Status run_into(PairOutput& out) {
    const auto& cap = ec_.captured;
    const int na = longest_take(ec_, a_, ec_.neutral), nb = longest_take(ec_, b_, ec_.neutral);
    if (na < 0 || nb < 0)
      return make_error(ErrorCode::usage, "pair " + a_ + ">" + b_ + ": both actions need a '" + ec_.neutral + "' clip");
    const double ft = cap[na].animation.frame_time;
    const int crossfade = static_cast<int>(std::lround(o_.crossfade_seconds / ft));

    std::set<std::int64_t> hidden_ids;  // every styled clip of both families
    for (const auto& c : cap)
      if (c.record.style != ec_.neutral && in_pair_family(c.record.action)) hidden_ids.insert(c.record.id);
    SF_ASSIGN(const std::vector<transfer::LibraryClip> library, visible_library(cap, motion_, ec_.neutral, hidden_ids, ec_.source));
    std::string topology, topology_b;
    for (const auto& c : library) {
      if (c.id == cap[na].record.id) topology = c.skeleton;
      if (c.id == cap[nb].record.id) topology_b = c.skeleton;
    }
    if (topology != topology_b)
      return make_error(ErrorCode::usage, "pair " + a_ + ">" + b_ + ": the two actions' '" + ec_.neutral +
                                              "' clips have different skeletons and cannot be joined");
    const std::vector<transfer::LibraryClip> clips = of_skeleton(library, topology);

    SF_ASSIGN(const std::vector<Judge> judges, train_pair_judges());
    // Segment features kept until every style is done: each set (the joined real clips'
    // segment s, a method's outputs' segment s) is read against its own centre.
    std::vector<std::array<Eigen::VectorXd, 2>> truth_x, item_x;

    auto joined = motion::splice(cap[na].animation, cap[nb].animation, crossfade, motion_.up_axis);
    if (!joined.ok())
      return make_error(ErrorCode::usage, "pair " + a_ + ">" + b_ + ", '" + ec_.neutral + "' clips: " + joined.error().message);
    const motion::Animation input = std::move(*joined);
    const std::array<Eigen::VectorXd, 2> x_in = segment_features(input, cap[na].animation.frame_count, crossfade);
    const int in_len = input.frame_count;
    const Split split = ec_.split.at(ec_.families.at(a_));

    for (const std::string& style : pair_styles()) {
      const int sa = longest_take(ec_, a_, style), sb = longest_take(ec_, b_, style);
      auto joined_truth = motion::splice(cap[sa].animation, cap[sb].animation, crossfade, motion_.up_axis);
      if (!joined_truth.ok())
        return make_error(ErrorCode::usage, "pair " + a_ + ">" + b_ + ", style '" + style + "': " + joined_truth.error().message);
      const motion::Animation truth = std::move(*joined_truth);
      const std::array<Eigen::VectorXd, 2> x_truth = segment_features(truth, cap[sa].animation.frame_count, crossfade);
      out.truths.push_back(HeterogeneousTruth{a_, b_, style, split, {}});
      truth_x.push_back(x_truth);
      const double truth_jerk = jerk(truth);

      // Scores one output of the joined clip as an item.
      auto score = [&](const std::string& name, const motion::Animation& output, double skate) {
        HeterogeneousItem item;
        item.first = a_;
        item.second = b_;
        item.style = style;
        item.method = name;
        item.split = split;
        const auto seg = segments(cap[na].animation.frame_count, in_len, crossfade);
        for (int s = 0; s < 2; ++s) item.frames[s] = seg[s].second - seg[s].first;
        item.skate_out = skate;
        const std::array<Eigen::VectorXd, 2> x_out = segment_features(output, cap[na].animation.frame_count, crossfade);
        item_x.push_back(x_out);
        for (int s = 0; s < 2; ++s) {
          const double base = judges.front().distance(x_in[s], x_truth[s]);
          item.segment[s].distance_ratio = base > 0 ? judges.front().distance(x_out[s], x_truth[s]) / base : 1.0;
        }
        Sha256 h;
        h.update(std::string_view(reinterpret_cast<const char*>(output.values.data()), output.values.size() * sizeof(double)));
        item.output_digest = h.hex();
        item.jerk = jerk(output);
        item.jerk_truth = truth_jerk;
        out.items.push_back(std::move(item));
      };
      for (const MethodSpec& method : o_.methods) {
        if (method.identity) {
          score(method.name, input, own_contact_skate(input));
          continue;
        }
        // The joined clip; with segment_reference also each neutral clip alone.
        std::vector<motion::Animation> targets = {input};
        if (o_.segment_reference) {
          targets.push_back(cap[na].animation);
          targets.push_back(cap[nb].animation);
        }
        SF_ASSIGN(const auto res, synthesize(clips, ec_.neutral, style, method.settings, targets));
        score(method.name, res[0].animation, own_contact_skate(res[0].animation));
        if (o_.segment_reference) {
          auto apart = motion::splice(res[1].animation, res[2].animation, crossfade, motion_.up_axis);
          if (!apart.ok()) return make_error(ErrorCode::internal, "pair " + a_ + ">" + b_ + ": " + apart.error().message);
          score(method.name + kApartSuffix, *apart, own_contact_skate(*apart));
        }
      }
    }
    judge_sets(judges, truth_x, item_x, out);
    return {};
  }

  // The verdicts: the truths' segment s against the centre of every truth's segment s,
  // each method's against the centre of that method's outputs.
  static void judge_sets(const std::vector<Judge>& judges, const std::vector<std::array<Eigen::VectorXd, 2>>& truth_x,
                         const std::vector<std::array<Eigen::VectorXd, 2>>& item_x, PairOutput& out) {
    auto centre = [](const std::vector<std::array<Eigen::VectorXd, 2>>& x, const std::vector<std::string>& styles,
                     const std::vector<std::size_t>& rows, int s) {
      std::vector<Eigen::VectorXd> v;
      std::vector<std::string> st;
      for (std::size_t r : rows) v.push_back(x[r][s]), st.push_back(styles[r]);
      return action_centre(v, st);
    };
    std::vector<std::string> truth_styles, item_styles;
    std::vector<std::size_t> all_truths;
    for (std::size_t t = 0; t < out.truths.size(); ++t) truth_styles.push_back(out.truths[t].style), all_truths.push_back(t);
    for (const auto& it : out.items) item_styles.push_back(it.style);
    for (int s = 0; s < 2 && !all_truths.empty(); ++s) {
      const Eigen::VectorXd c = centre(truth_x, truth_styles, all_truths, s);
      for (std::size_t t = 0; t < out.truths.size(); ++t)
        for (const Judge& j : judges) out.truths[t].verdict[s][j.spec().name] = j.judge(truth_x[t][s] - c, out.truths[t].style);
    }
    std::map<std::string, std::vector<std::size_t>> by_method;
    for (std::size_t i = 0; i < out.items.size(); ++i) by_method[out.items[i].method].push_back(i);
    for (const auto& [method, rows] : by_method)
      for (int s = 0; s < 2; ++s) {
        const Eigen::VectorXd c = centre(item_x, item_styles, rows, s);
        for (std::size_t i : rows)
          for (const Judge& j : judges)
            out.items[i].segment[s].verdict[j.spec().name] = j.judge(item_x[i][s] - c, out.items[i].style);
      }
  }

  const EvalCorpus& ec_;
  const HeterogeneousOptions& o_;
  const motion::MotionSettings& motion_;
  std::string a_, b_;
};

}  // namespace

Result<HeterogeneousReport> run_heterogeneous(const corpus::Corpus& corpus, const HeterogeneousOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o.methods.empty()) return make_error(ErrorCode::usage, "no method to evaluate");
  for (const auto& m : o.methods)
    if (m.copy) return make_error(ErrorCode::usage, "the copy control belongs to the held-out evaluation, not --heterogeneous");
  if (!(o.crossfade_seconds >= 0) || o.crossfade_seconds > 10)
    return make_error(ErrorCode::usage, "the crossfade must be between 0 and 10 s");
  const int threads = o.threads > 0 ? o.threads : omp_get_max_threads();
  SF_ASSIGN(const EvalCorpus ec, load_eval_corpus(corpus, o.families, threads));
  motion::MotionSettings motion;
  bool have = false;
  for (const auto& m : o.methods)
    if (!m.identity) {
      if (have && (m.settings.motion.up_axis != motion.up_axis || m.settings.motion.rotations != motion.rotations))
        return make_error(ErrorCode::usage, "the methods of one evaluation must share their DOF settings");
      motion = m.settings.motion;
      have = true;
    }

  HeterogeneousReport rep;
  rep.neutral = ec.neutral;
  rep.families = ec.families;
  rep.split = ec.split;
  rep.pairs = o.pairs.empty() ? heterogeneous_pairs(ec.evaluable, ec.families, ec.split) : o.pairs;
  std::set<std::string> evaluable_actions;
  for (const auto& [a, s] : ec.evaluable) evaluable_actions.insert(a);
  for (const auto& [a, b] : rep.pairs) {
    for (const std::string* x : {&a, &b})
      if (!evaluable_actions.count(*x))
        return make_error(ErrorCode::usage, "pair " + a + ">" + b + ": '" + *x +
                                                "' is not an evaluable action (it needs '" + ec.neutral +
                                                "' clips and styled clips)");
    const std::string &fa = ec.families.at(a), &fb = ec.families.at(b);
    if (fa == fb)
      return make_error(ErrorCode::usage, "pair " + a + ">" + b + ": both actions are of family '" + fa +
                                              "' (a pair joins two families)");
    // A pair across the split would put test clips in the dev tables settings are chosen from.
    if (ec.split.at(fa) != ec.split.at(fb))
      return make_error(ErrorCode::usage, "pair " + a + ">" + b + ": family '" + fa + "' is in the " +
                                              to_string(ec.split.at(fa)) + " split and '" + fb + "' in the " +
                                              to_string(ec.split.at(fb)) + " split (a pair stays in one split)");
  }
  if (rep.pairs.empty()) return make_error(ErrorCode::usage, "no pair of actions of different families to join");

  std::vector<PairOutput> outs(rep.pairs.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int p = 0; p < static_cast<int>(rep.pairs.size()); ++p) outs[p] = PairRunner(ec, o, motion, rep.pairs[p]).run();
  for (auto& po : outs) {
    if (po.error) return *po.error;
    for (auto& i : po.items) rep.items.push_back(std::move(i));
    for (auto& t : po.truths) rep.truths.push_back(std::move(t));
  }
  nlohmann::json methods = nlohmann::json::array();
  for (const auto& m : o.methods)
    methods.push_back({{"name", m.name}, {"settings", m.identity ? nlohmann::json() : transfer::to_json(m.settings)}});
  nlohmann::json pairs = nlohmann::json::array();
  for (const auto& [a, b] : rep.pairs) pairs.push_back({a, b});
  rep.config = {{"methods", methods},
                {"pairs", pairs},
                {"styles", o.styles},
                {"families_spec", o.families},
                {"crossfade_seconds", o.crossfade_seconds},
                {"segment_reference", o.segment_reference},
                {"threads", threads}};
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace stylefill::eval
