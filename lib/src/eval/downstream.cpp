#include "stylefill/eval/downstream.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <optional>
#include <set>

#include "stylefill/eval/centre.hpp"
#include "stylefill/eval/features.hpp"
#include "stylefill/eval/judge.hpp"
#include "stylefill/eval/metrics.hpp"
#include "stylefill/eval/setup.hpp"
#include "stylefill/transfer/settings_json.hpp"

namespace stylefill::eval {

namespace {

// The downstream classifiers: the evaluation's headline judge and its second family.
std::vector<JudgeSpec> downstream_judges() {
  std::vector<JudgeSpec> out;
  for (const auto& j : judges())
    if (j.name == "ridge" || j.name == "knn") out.push_back(j);
  return out;
}

struct FoldResult {
  DownstreamFold fold;
  std::vector<DownstreamCell> cells;
  std::optional<Error> error;
};

// A filled clip: which captured neutral clip it was made from, and its features.
struct Filled {
  int input = -1;  // index into captured
  motion::Animation animation;
  Eigen::VectorXd features;
};

class FoldRunner {
 public:
  FoldRunner(const EvalCorpus& ec, const DownstreamOptions& o, const Fold& fold) : ec_(ec), o_(o), fold_(fold) {}
  // Its state points into itself (lib_of_ into library_, the judges' sets into filled_).
  FoldRunner(const FoldRunner&) = delete;
  FoldRunner& operator=(const FoldRunner&) = delete;

  FoldResult run() {
    FoldResult fr;
    fr.fold.name = fold_.name;
    fr.fold.excluded_actions.assign(fold_.excluded_actions.begin(), fold_.excluded_actions.end());
    if (auto st = run_into(fr); !st.ok()) fr.error = st.take_error();
    return fr;
  }

 private:
  bool hidden(int i) const {
    const auto& r = ec_.captured[i].record;
    return fold_.hides(r.action, r.style, ec_.neutral);
  }
  bool styled(int i) const {
    const auto& r = ec_.captured[i].record;
    return r.style != ec_.neutral && ec_.neutral_mean.count(r.action);
  }
  const corpus::ClipRecord& rec(int i) const { return ec_.captured[i].record; }

  // Judges trained on captured clips `idx` plus filled clips, each set centred on its
  // own action centre: the captured clips of an action on theirs, its fills on theirs.
  Result<std::vector<Judge>> train(const std::vector<int>& idx,
                                   const std::vector<std::pair<const Filled*, std::string>>& filled,
                                   TrainingSet* record) const {
    JudgeSets sets;
    for (int i : idx) {
      sets.add(rec(i).action, 0, ec_.features[i], rec(i).style);
      record->captured_ids.push_back(rec(i).id);
    }
    for (const auto& [f, style] : filled) sets.add(rec(f->input).action, 1, f->features, style);
    record->filled = static_cast<int>(filled.size());
    const int joints = ec_.captured.front().animation.skeleton->joint_count();
    return train_judges(downstream_judges(), sets.rows(ec_.families), joints);
  }

  // The centre of captured clips `idx` (one action's), or of filled clips.
  Eigen::VectorXd centre_of(const std::vector<int>& idx) const {
    std::vector<Eigen::VectorXd> x;
    std::vector<std::string> styles;
    for (int i : idx) x.push_back(ec_.features[i]), styles.push_back(rec(i).style);
    return action_centre(x, styles);
  }
  Eigen::VectorXd fill_centre(const std::map<std::pair<std::string, std::string>, std::vector<Filled>>& filled,
                              const std::string& action) const {
    std::vector<Eigen::VectorXd> x;
    std::vector<std::string> styles;
    for (const auto& [cell, fs] : filled)
      if (cell.first == action)
        for (const auto& f : fs) x.push_back(f.features), styles.push_back(cell.second);
    return action_centre(x, styles);
  }

  // Eq. 5 core transfer of captured clip `input` with `library` as the only examples
  // (one action): the same-action form of the transfer.
  Result<motion::Animation> same_action_transfer(std::vector<transfer::LibraryClip> library, const std::string& style,
                                                 int input) const {
    const std::vector<motion::Animation> targets = {ec_.captured[input].animation};
    SF_ASSIGN(auto res, synthesize(std::move(library), ec_.neutral, style, o_.settings, targets));
    return std::move(res.front().animation);
  }

  Status run_into(FoldResult& fr) {
    SF_TRY(hide(fr));
    SF_TRY(fill());
    SF_TRY(train_classifiers(fr));
    // Readings: each action's hidden real clips on their own centre, every synthesized
    // clip of the action on the centre of its fills (no hidden clip reaches either).
    for (const auto& [a, s] : fold_.cells) {
      if (real_centre_.count(a)) continue;
      std::vector<int> of_action;
      for (int i : hidden_styled_)
        if (rec(i).action == a) of_action.push_back(i);
      real_centre_[a] = centre_of(of_action);
      synth_centre_[a] = fill_centre(filled_, a);
    }
    for (const auto& cell : fold_.cells) SF_TRY(score_cell(cell, fr));
    return {};
  }

  // The limited corpus: every clip the fold does not hide. The fill's library is it.
  Status hide(FoldResult& fr) {
    std::set<std::int64_t> hidden_ids;
    for (int i = 0; i < static_cast<int>(ec_.captured.size()); ++i)
      if (hidden(i)) hidden_ids.insert(rec(i).id);
    SF_ASSIGN(library_, visible_library(ec_.captured, o_.settings.motion, ec_.neutral, hidden_ids, ec_.source));
    for (const auto& c : library_) fr.fold.library_ids.push_back(c.id);
    for (const auto& c : library_) lib_of_[c.id] = &c;
    for (int i = 0; i < static_cast<int>(ec_.captured.size()); ++i)
      if (rec(i).style == ec_.neutral) neutral_of_[rec(i).action].push_back(i);
    return {};
  }
  const transfer::LibraryClip& lib(int i) const { return *lib_of_.at(rec(i).id); }

  // enhanced: the fold's cells filled from the limited corpus, per style and skeleton,
  // as enhance groups its work.
  Status fill() {
    std::vector<std::string> styles;
    for (const auto& [a, s] : fold_.cells)
      if (std::find(styles.begin(), styles.end(), s) == styles.end()) styles.push_back(s);
    std::vector<std::pair<std::string, std::string>> groups;  // (style, topology)
    for (const std::string& style : styles)
      for (const auto& [a, s] : fold_.cells)
        if (s == style)
          for (int i : neutral_of_[a]) {
            const std::pair<std::string, std::string> g{style, lib(i).skeleton};
            if (std::find(groups.begin(), groups.end(), g) == groups.end()) groups.push_back(g);
          }
    for (const auto& [style, topology] : groups) {
      std::vector<int> inputs;
      std::vector<std::string> actions;
      for (const auto& [a, s] : fold_.cells)
        if (s == style)
          for (int i : neutral_of_[a])
            if (lib(i).skeleton == topology) {
              inputs.push_back(i);
              actions.push_back(a);
            }
      std::vector<motion::Animation> targets;
      for (int i : inputs) targets.push_back(ec_.captured[i].animation);
      SF_ASSIGN(auto results, synthesize(of_skeleton(library_, topology), ec_.neutral, style, o_.settings, targets));
      for (std::size_t k = 0; k < results.size(); ++k) {
        Filled f;
        f.input = inputs[k];
        f.animation = std::move(results[k].animation);
        f.features = clip_features(f.animation);
        filled_[{actions[k], style}].push_back(std::move(f));
      }
    }
    return {};
  }

  // The classifiers of limited and enhanced (full is trained per scored clip).
  Status train_classifiers(FoldResult& fr) {
    std::vector<int> visible_styled;
    for (int i = 0; i < static_cast<int>(ec_.captured.size()); ++i)
      if (styled(i)) (hidden(i) ? hidden_styled_ : visible_styled).push_back(i);
    if (visible_styled.empty())
      return make_error(ErrorCode::usage, "fold '" + fold_.name + "' hides every styled clip of the corpus: the limited "
                                          "corpus has nothing to train a classifier on (use a protocol that hides less)");
    std::vector<std::pair<const Filled*, std::string>> filled_list;
    for (const auto& [cell, fs] : filled_)
      for (const auto& f : fs) filled_list.push_back({&f, cell.second});
    SF_ASSIGN(limited_, train(visible_styled, {}, &fr.fold.limited));
    SF_ASSIGN(enhanced_, train(visible_styled, filled_list, &fr.fold.enhanced));
    return {};
  }

  Status score_cell(const std::pair<std::string, std::string>& cell, FoldResult& fr) {
    const auto& [action, style] = cell;
    DownstreamCell dc;
    dc.fold = fold_.name;
    dc.family = ec_.families.at(action);
    dc.split = ec_.split.at(dc.family);
    dc.action = action;
    dc.style = style;
    std::vector<int> reals;
    for (int i : hidden_styled_)
      if (rec(i).action == action && rec(i).style == style) reals.push_back(i);
    dc.real = static_cast<int>(reals.size());
    SF_TRY(classify_reals(cell, reals, dc, fr));
    for (const Filled& own : filled_[cell]) SF_TRY(transfer_input(cell, own, reals, dc));
    for (int v = 0; v < 3; ++v)
      if (dc.transfer_pairs[v] > 0) {
        dc.transfer_error[v] /= dc.transfer_pairs[v];
        dc.transfer_percent[v] /= dc.transfer_pairs[v];
      }
    fr.cells.push_back(std::move(dc));
    return {};
  }

  // The classifiers' verdicts on the cell's hidden real clips: limited, enhanced, and
  // full (every styled clip but the one scored).
  Status classify_reals(const std::pair<std::string, std::string>& cell, const std::vector<int>& reals, DownstreamCell& dc,
                        FoldResult& fr) const {
    const auto& [action, style] = cell;
    for (const auto& j : downstream_judges()) dc.classifier_hits[j.name] = {0, 0, 0};
    for (int c : reals) {
      const Eigen::VectorXd x = ec_.features[c] - real_centre_.at(action);
      std::vector<int> all_but_c;
      for (int i = 0; i < static_cast<int>(ec_.captured.size()); ++i)
        if (styled(i) && i != c) all_but_c.push_back(i);
      SF_ASSIGN(const std::vector<Judge> full, train(all_but_c, {}, &fr.fold.full[rec(c).id]));
      for (std::size_t j = 0; j < limited_.size(); ++j) {
        auto& hits = dc.classifier_hits[limited_[j].spec().name];
        hits[0] += limited_[j].judge(x, style).predicted == style;
        hits[1] += enhanced_[j].judge(x, style).predicted == style;
        hits[2] += full[j].judge(x, style).predicted == style;
      }
    }
    return {};
  }

  // Variant v's same-action transfer `out` scored against every real clip of the cell.
  void score_transfer(const std::pair<std::string, std::string>& cell, const std::vector<int>& reals, int v,
                      const motion::Animation& out, DownstreamCell& dc) const {
    const auto& [action, style] = cell;
    const bool hit = limited_.front().judge(clip_features(out) - synth_centre_.at(action), style).predicted == style;
    for (int c : reals) {
      const JointError e = dtw_joint_error(out, ec_.captured[c].animation);
      dc.transfer_pairs[v] += 1;
      dc.transfer_hits[v] += hit;
      dc.transfer_error[v] += e.mean;
      dc.transfer_percent[v] += e.percent_height;
    }
  }

  // The same-action transfer of one neutral input: limited (the fill's own output),
  // enhanced (another take's fill as the styled example) and full (another real take).
  Status transfer_input(const std::pair<std::string, std::string>& cell, const Filled& own, const std::vector<int>& reals,
                        DownstreamCell& dc) {
    const auto& [action, style] = cell;
    const int input = own.input;
    score_transfer(cell, reals, 0, own.animation, dc);
    const Filled* src = &own;
    for (const Filled& f : filled_[cell])
      if (f.input != input) src = &f;
    if (src == &own) dc.copy_back = true;
    {
      SF_ASSIGN(motion::Motion m, motion::decompose(src->animation, o_.settings.motion, lib(src->input).motion->reference));
      transfer::LibraryClip s = lib(src->input);
      s.id = -1;
      s.name = s.name + "--" + style;
      s.style = style;
      s.take = s.take + "-gen";
      s.motion = std::make_shared<const motion::Motion>(std::move(m));
      SF_ASSIGN(const motion::Animation out, same_action_transfer({lib(src->input), std::move(s)}, style, input));
      score_transfer(cell, reals, 1, out, dc);
    }
    // full: another real take of the cell as the source, for each real clip scored.
    for (int c : reals) {
      std::vector<transfer::LibraryClip> ex;
      for (int i : neutral_of_[action]) ex.push_back(lib(i));
      bool any = false;
      for (int other : reals)
        if (other != c) {
          SF_ASSIGN(motion::Motion m,
                    motion::decompose(ec_.captured[other].animation, o_.settings.motion, lib(input).motion->reference));
          transfer::LibraryClip s = lib(input);
          s.id = rec(other).id;
          s.name = rec(other).name;
          s.style = style;
          s.take = rec(other).take;
          s.hash = rec(other).hash;
          s.motion = std::make_shared<const motion::Motion>(std::move(m));
          ex.push_back(std::move(s));
          any = true;
        }
      if (!any) continue;
      SF_ASSIGN(const motion::Animation out, same_action_transfer(std::move(ex), style, input));
      score_transfer(cell, {c}, 2, out, dc);
    }
    return {};
  }

  // The fold's state, stage by stage: hide, fill, train_classifiers, the centres.
  std::vector<transfer::LibraryClip> library_;
  std::map<std::int64_t, const transfer::LibraryClip*> lib_of_;
  std::map<std::string, std::vector<int>> neutral_of_;  // action -> captured indices
  std::map<std::pair<std::string, std::string>, std::vector<Filled>> filled_;
  std::vector<int> hidden_styled_;
  std::vector<Judge> limited_, enhanced_;
  std::map<std::string, Eigen::VectorXd> real_centre_, synth_centre_;
  const EvalCorpus& ec_;
  const DownstreamOptions& o_;
  const Fold& fold_;
};

}  // namespace

Result<DownstreamReport> run_downstream(const corpus::Corpus& corpus, const DownstreamOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const int threads = o.threads > 0 ? o.threads : omp_get_max_threads();
  // The judges read a hidden action's clips against the mean of its styles; a cell fold
  // hides one style, which would be read against itself.
  if (o.protocol == Protocol::cell)
    return make_error(ErrorCode::usage, "--downstream hides whole actions: use --protocol action or family, not cell");
  SF_ASSIGN(const EvalCorpus ec, load_eval_corpus(corpus, o.families, threads));
  std::vector<std::pair<std::string, std::string>> cells = o.cells.empty() ? ec.evaluable : o.cells;
  for (const auto& c : cells)
    if (std::find(ec.evaluable.begin(), ec.evaluable.end(), c) == ec.evaluable.end())
      return make_error(ErrorCode::usage, "cell " + c.first + ":" + c.second + " cannot be held out (it needs real clips, and '" +
                                              ec.neutral + "' clips of its action)");
  const std::vector<Fold> folds = make_folds(o.protocol, cells, ec.families);
  std::vector<FoldResult> out(folds.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int f = 0; f < static_cast<int>(folds.size()); ++f) out[f] = FoldRunner(ec, o, folds[f]).run();
  DownstreamReport rep;
  rep.neutral = ec.neutral;
  rep.protocol = o.protocol;
  rep.families = ec.families;
  rep.split = ec.split;
  for (auto& f : out) {
    if (f.error) return *f.error;
    rep.folds.push_back(std::move(f.fold));
    for (auto& c : f.cells) rep.cells.push_back(std::move(c));
  }
  nlohmann::json judges_used = nlohmann::json::array();
  for (const auto& j : downstream_judges()) judges_used.push_back(j.name);
  rep.config = {{"protocol", to_string(o.protocol)}, {"families_spec", o.families}, {"cells", cells.size()},
                {"fill_settings", transfer::to_json(o.settings)}, {"judges", judges_used}, {"threads", threads}};
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace stylefill::eval
