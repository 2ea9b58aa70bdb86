#include "stylefill/eval/loo.hpp"

#include <omp.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>

#include "stylefill/base/sha256.hpp"
#include "stylefill/library/library.hpp"
#include "stylefill/library/synthesize.hpp"
#include "stylefill/eval/centre.hpp"
#include "stylefill/eval/content_judge.hpp"
#include "stylefill/eval/features.hpp"
#include "stylefill/eval/metrics.hpp"
#include "stylefill/eval/setup.hpp"
#include "stylefill/eval/table1.hpp"
#include "stylefill/motion/fk.hpp"
#include "stylefill/transfer/settings_json.hpp"

namespace stylefill::eval {

namespace {

std::vector<std::string> split_on(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) out.push_back(item);
  return out;
}

template <class T>
Result<T> strict_number(const std::string& text, const std::string& what) {
  T v{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size())
    return make_error(ErrorCode::usage, what + ": '" + text + "' is not a number");
  return v;
}

void hash_doubles(Sha256& h, std::span<const double> v) {
  h.update(std::string_view(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double)));
}

// Everything a fold needs that does not depend on the fold.
struct Shared {
  const EvalOptions* options = nullptr;
  std::string neutral, source;
  const std::vector<library::CapturedClip>* captured = nullptr;
  std::vector<Eigen::VectorXd> features;             // per captured clip
  std::map<std::string, Eigen::VectorXd> neutral_mean;  // per action
  std::map<std::string, std::string> family;
  std::map<std::string, Split> split;
  std::vector<int> ks;
  motion::MotionSettings motion;
  std::map<std::string, int> half;  // judge_half per action
};

// The hidden clips' own numbers, which do not depend on the method.
struct HiddenClip {
  int index = -1;  // into captured
  std::optional<motion::Motion> motion;  // decomposed with the fold's reference (NPSS)
  double jerk = 0, skate = 0, low_foot = 0;  // method-independent, computed once per fold
};

// The hidden clip's own jerk and foot skate (heights/s), as the pipeline measures them.
HiddenClip hidden_clip(const motion::Animation& a, int index) {
  HiddenClip h;
  h.index = index;
  h.jerk = jerk(a);
  h.skate = own_contact_skate(a);
  h.low_foot = low_foot_speed(a);
  return h;
}

struct FoldOutput {
  FoldInfo info;
  std::vector<CellResult> rows;
  std::optional<Error> error;
};

// A (cell, method) measured but not yet judged: the style judges read its fills against
// the centre of all fills of the same action and method, so they wait for the fold's end.
struct Pending {
  CellResult row;
  std::vector<Eigen::VectorXd> fills;  // clip_features per synthesized clip
  std::vector<int> inputs;             // indices into captured
  std::vector<int> hidden;             // indices into captured
};

// Stage "measure": one (cell, method) from its synthesized clips, all but the style verdicts.
Pending measure(const Shared& sh, const Fold& fold, int half, const Judge& distance_judge, const ContentJudge& content,
                const std::pair<std::string, std::string>& cell, const MethodSpec& method, int k,
                const std::vector<int>& inputs, const std::vector<motion::Animation>& outputs,
                const std::vector<transfer::ClipMetrics>& metrics, const std::vector<HiddenClip>& hidden,
                const motion::RotationReferencePtr& reference) {
  const auto& cap = *sh.captured;
  const auto& [action, style] = cell;
  Pending p;
  CellResult& r = p.row;
  r.protocol = sh.options->protocols.front();
  r.fold = fold.name;
  r.half = half;
  r.family = sh.family.at(action);
  r.split = sh.split.at(r.family);
  r.action = action;
  r.style = style;
  r.method = method.name;
  r.restricted_k = k;
  p.inputs = inputs;
  for (const auto& h : hidden) p.hidden.push_back(h.index);
  for (const auto& a : outputs) p.fills.push_back(clip_features(a));
  r.real = static_cast<int>(hidden.size());
  r.identity = static_cast<int>(inputs.size());
  r.synth = static_cast<int>(outputs.size());
  for (const auto& f : p.fills) r.content_hit += content.action(f) == action;
  for (const auto& h : hidden) r.content_real_hit += content.action(sh.features[h.index]) == action;
  for (int i : inputs) r.content_identity_hit += content.action(sh.features[i]) == action;

  for (const auto& h : hidden) {
    r.jerk_real += h.jerk / hidden.size();
    r.skate_real += h.skate / hidden.size();
    r.low_foot_real += h.low_foot / hidden.size();
  }
  Sha256 digest;
  const double nin = static_cast<double>(outputs.size());
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const motion::Animation& out = outputs[i];
    const motion::Animation& in = cap[inputs[i]].animation;
    hash_doubles(digest, out.values);
    double ratio = 0, np = 0, de = 0, dp = 0;
    auto mo = motion::decompose(out, sh.motion, reference);
    for (const auto& h : hidden) {
      const double dn = distance_judge.distance(sh.features[inputs[i]], sh.features[h.index]);
      const double ds = distance_judge.distance(p.fills[i], sh.features[h.index]);
      ratio += (dn > 0 ? ds / dn : 1.0) / hidden.size();
      if (mo.ok() && h.motion) np += npss(*mo, *h.motion) / hidden.size();
      const JointError je = dtw_joint_error(out, cap[h.index].animation);
      de += je.mean / hidden.size();
      dp += je.percent_height / hidden.size();
    }
    r.distance_ratio += ratio / nin;
    r.npss += np / nin;
    r.dtw_error += de / nin;
    r.dtw_percent += dp / nin;
    double skate_in = metrics[i].skate_input, skate_out = metrics[i].skate_clean;
    // The identity's and the copy's skate are the clips' own, measured with the same contacts.
    if (method.identity || method.copy) skate_in = skate_out = own_contact_skate(in);
    if (method.copy) skate_out = own_contact_skate(out);
    r.skate_input += skate_in / nin;
    r.skate_output += skate_out / nin;
    r.skate_own += own_contact_skate(out) / nin;
    r.low_foot_input += low_foot_speed(in) / nin;
    r.low_foot_output += low_foot_speed(out) / nin;
    r.hover += planted_foot_height(out, in) / nin;
    r.jerk_input += jerk(in) / nin;
    r.jerk_output += jerk(out) / nin;
    r.root_deviation = std::max(r.root_deviation, metrics[i].max_root_path_deviation);
    r.bone_deviation = std::max(r.bone_deviation, bone_length_deviation(out, in));
    r.non_finite += non_finite_count(out);
  }
  r.synth_digest = digest.hex();
  return p;
}

// The clips of `action` the judges read beside a set under test: its visible real styled
// clips of the styles the set lacks (the cell protocol's other styles; none when every
// styled clip of the action is hidden).
void add_visible_styles(const Shared& sh, const Fold& fold, const std::string& action, std::vector<Eigen::VectorXd>& x,
                        std::vector<std::string>& styles) {
  const auto& cap = *sh.captured;
  const std::set<std::string> have(styles.begin(), styles.end());
  for (std::size_t i = 0; i < cap.size(); ++i) {
    const auto& rec = cap[i].record;
    if (rec.action != action || rec.style == sh.neutral || have.count(rec.style) ||
        fold.hides(rec.action, rec.style, sh.neutral))
      continue;
    x.push_back(sh.features[i]);
    styles.push_back(rec.style);
  }
}

// Stage "judge": every style judge's verdicts on the pending rows, each set (the fills of
// one action and method, the action's hidden real clips, its unchanged inputs) read
// against its own action centre (eval/centre.hpp).
void judge_pending(const Shared& sh, const Fold& fold, const std::vector<Judge>& judges, std::vector<Pending>& pending) {
  // Rows of one action, method and k share their fills' centre.
  std::map<std::tuple<std::string, std::string, int>, std::vector<Pending*>> sets;
  for (auto& p : pending) sets[{p.row.action, p.row.method, p.row.restricted_k}].push_back(&p);
  auto centre_of = [&](const std::string& action, std::vector<Eigen::VectorXd> x, std::vector<std::string> styles) {
    add_visible_styles(sh, fold, action, x, styles);
    return action_centre(x, styles);
  };
  for (auto& [key, rows] : sets) {
    const std::string& action = std::get<0>(key);
    std::vector<Eigen::VectorXd> fills, real, inputs;
    std::vector<std::string> fill_styles, real_styles, input_styles;
    for (const Pending* p : rows) {
      for (const auto& f : p->fills) fills.push_back(f), fill_styles.push_back(p->row.style);
      for (int h : p->hidden) real.push_back(sh.features[h]), real_styles.push_back(p->row.style);
      for (int i : p->inputs) inputs.push_back(sh.features[i]), input_styles.push_back(p->row.style);
    }
    const Eigen::VectorXd c_fill = centre_of(action, fills, fill_styles), c_real = centre_of(action, real, real_styles),
                          c_input = centre_of(action, inputs, input_styles);
    for (Pending* p : rows) {
      CellResult& r = p->row;
      const std::string& style = r.style;
      for (const Judge& j : judges) {
        JudgeScore js;
        js.judge = j.spec().name;
        for (int h : p->hidden) js.real_hit += j.judge(sh.features[h] - c_real, style).predicted == style;
        for (int i : p->inputs) js.identity_hit += j.judge(sh.features[i] - c_input, style).predicted == style;
        for (const auto& f : p->fills) {
          js.synth.push_back(j.judge(f - c_fill, style));
          js.synth_hit += js.synth.back().predicted == style;
        }
        r.judges.push_back(std::move(js));
      }
      const JudgeScore& head = r.judges.front();
      r.real_hit = head.real_hit;
      r.identity_hit = head.identity_hit;
      r.synth_hit = head.synth_hit;
      for (const auto& v : head.synth) r.predicted.push_back(v.predicted);
    }
  }
}

// The copy control's "fill" of (action, style) for each input: the real clip of `style`
// from the nearest source action (by skeletal power) that has one among `clips`.
std::optional<int> copy_source(const std::vector<std::string>& sources, const std::string& style,
                               const std::vector<transfer::LibraryClip>& clips, const std::map<std::int64_t, int>& index_of) {
  for (const std::string& src : sources)
    for (const auto& c : clips)
      if (c.action == src && c.style == style) return index_of.at(c.id);
  return std::nullopt;
}

// With disjoint judges (half 0 or 1): may a clip of this action teach the style (be a
// source), or train the judge? Without (half < 0), both.
bool source_ok(const Shared& sh, const Fold& fold, int half, const std::string& action) {
  return half < 0 || fold.excluded_actions.count(action) || sh.half.at(action) == half;
}
bool judge_ok(const Shared& sh, int half, const std::string& action) { return half < 0 || sh.half.at(action) != half; }

// Stage "hide": the library and its rotation reference from the fold's visible clips
// (and, with disjoint judges, the styled clips of the source half only).
Result<std::vector<transfer::LibraryClip>> hide(const Shared& sh, const Fold& fold, int half, FoldInfo& info) {
  const auto& cap = *sh.captured;
  auto hides = [&](const library::CapturedClip& c) { return fold.hides(c.record.action, c.record.style, sh.neutral); };
  std::set<std::int64_t> hidden_ids;
  for (const auto& c : cap)
    if (hides(c) || (c.record.style != sh.neutral && !source_ok(sh, fold, half, c.record.action))) hidden_ids.insert(c.record.id);
  info.hidden_clips = 0;
  for (const auto& c : cap) info.hidden_clips += hides(c);
  SF_ASSIGN(auto library, visible_library(cap, sh.motion, sh.neutral, hidden_ids, sh.source));
  info.library_clips = static_cast<int>(library.size());
  Sha256 h;
  if (!library.empty() && library.front().motion->reference)
    for (const auto& q : library.front().motion->reference->joint) hash_doubles(h, {q.coeffs().data(), 4});
  info.reference_digest = h.hex();
  return library;
}

struct FoldJudges {
  std::vector<Judge> style;
  ContentJudge content;
};

// Stage "train": the style judges on the visible styled clips, each centred on its
// action's mean over styles; the content judge on every neutral clip and the visible
// styled ones.
Result<FoldJudges> train(const Shared& sh, const Fold& fold, int half, FoldInfo& info) {
  const auto& cap = *sh.captured;
  JudgeSets sets;
  std::vector<Eigen::VectorXd> neutral_x, styled_x;
  std::vector<std::string> neutral_a, styled_a;
  for (std::size_t i = 0; i < cap.size(); ++i) {
    const auto& rec = cap[i].record;
    if (!sh.neutral_mean.count(rec.action)) continue;
    // Every action's neutral clips are visible (they are the fills' inputs): each is a
    // prototype of the content judge, whichever half the style judges train on.
    if (rec.style == sh.neutral) {
      neutral_x.push_back(sh.features[i]);
      neutral_a.push_back(rec.action);
      continue;
    }
    if (!judge_ok(sh, half, rec.action) || !fold.judge_may_see(rec.action, rec.style, sh.neutral)) continue;
    sets.add(rec.action, 0, sh.features[i], rec.style);
    styled_x.push_back(sh.features[i]);
    styled_a.push_back(rec.action);
  }
  const CentredRows rows = sets.rows(sh.family);
  Sha256 jd;
  for (std::size_t i = 0; i < rows.x.size(); ++i) {
    hash_doubles(jd, {rows.x[i].data(), static_cast<std::size_t>(rows.x[i].size())});
    jd.update(rows.styles[i] + "\n");
  }
  info.judge_clips = static_cast<int>(rows.x.size());
  info.judge_digest = jd.hex();
  const int joints = cap.front().animation.skeleton->joint_count();
  auto style = train_judges(eval::judges(), rows, joints);
  if (!style.ok())
    return make_error(ErrorCode::usage, "fold '" + fold.name + "'" + (half < 0 ? "" : ", judge half " + std::to_string(half)) +
                                            ": " + style.error().message);
  FoldJudges out{std::move(*style), ContentJudge::train(neutral_x, neutral_a, styled_x, styled_a)};
  for (const Judge& j : out.style) info.ridge_weights.push_back(j.ridge_weight());
  return out;
}

// One fold's work after hide and train, per style and database group.
struct FoldWork {
  const Shared& sh;
  const Fold& fold;
  int half;
  const std::vector<transfer::LibraryClip>& library;
  const FoldJudges& judges;
  std::map<std::int64_t, const transfer::LibraryClip*> by_id;
  std::map<std::int64_t, int> index_of;  // captured clip id -> index
  std::vector<Pending> pending;

  FoldWork(const Shared& s, const Fold& f, int h, const std::vector<transfer::LibraryClip>& lib, const FoldJudges& j)
      : sh(s), fold(f), half(h), library(lib), judges(j) {
    for (const auto& c : library) by_id[c.id] = &c;
    for (std::size_t i = 0; i < sh.captured->size(); ++i) index_of[(*sh.captured)[i].record.id] = static_cast<int>(i);
  }
  const library::CapturedClip& cap(int i) const { return (*sh.captured)[i]; }
  const transfer::LibraryClip& lib_of(int i) const { return *by_id.at(cap(i).record.id); }

  // Stages "synthesize" and "measure", per style of the fold (one database serves all
  // its actions; with k > 0 every cell gets its own database of the k nearest sources).
  Status run_style(const std::string& style) {
    std::vector<std::pair<std::string, std::string>> cells;
    for (const auto& c : fold.cells)
      if (c.second == style) cells.push_back(c);
    // Inputs per cell: the action's neutral clips (indices into captured).
    std::map<std::string, std::vector<int>> inputs;
    std::map<std::string, std::vector<HiddenClip>> hidden;
    for (std::size_t i = 0; i < sh.captured->size(); ++i) {
      const auto& rec = cap(static_cast<int>(i)).record;
      for (const auto& [a, s] : cells) {
        if (rec.action != a) continue;
        if (rec.style == sh.neutral) inputs[a].push_back(static_cast<int>(i));
        if (rec.style == s) hidden[a].push_back(hidden_clip(cap(static_cast<int>(i)).animation, static_cast<int>(i)));
      }
    }
    for (int k : sh.ks) {
      std::vector<std::vector<std::pair<std::string, std::string>>> groups;
      if (k == 0) groups.push_back(cells);
      else
        for (const auto& c : cells) groups.push_back({c});
      for (const auto& group : groups) SF_TRY(run_group(style, k, group, inputs, hidden));
    }
    return {};
  }

  // The source ranking (Table 1) of each cell's first input, from a core database of
  // `clips`; decomposes the cells' hidden clips with its reference (NPSS) on first use.
  Result<std::map<std::string, std::vector<std::string>>> rank_sources(
      const std::vector<transfer::LibraryClip>& clips, const std::string& style,
      const std::vector<std::pair<std::string, std::string>>& group, const std::vector<int>& targets_idx,
      const std::map<std::string, std::vector<int>>& inputs, std::map<std::string, std::vector<HiddenClip>>& hidden) const {
    std::vector<int> lengths;
    for (int i : targets_idx) lengths.push_back(cap(i).animation.frame_count);
    SF_ASSIGN(auto ranker, library::StyleSynthesizer::build(clips, sh.neutral, style, {}, lengths, 1));
    std::map<std::string, std::vector<std::string>> sources;
    for (const auto& [a, s] : group)
      for (const auto& [src, d] : ranker->action_distances(*lib_of(inputs.at(a).front()).motion)) sources[a].push_back(src);
    for (const auto& [a, s] : group)
      for (auto& h : hidden[a])
        if (!h.motion) {
          auto m = motion::decompose(cap(h.index).animation, sh.motion, ranker->db().reference());
          if (m.ok()) h.motion = std::move(*m);
        }
    return sources;
  }

  Status run_group(const std::string& style, int k, const std::vector<std::pair<std::string, std::string>>& group,
                   const std::map<std::string, std::vector<int>>& inputs, std::map<std::string, std::vector<HiddenClip>>& hidden) {
    std::vector<int> targets_idx;
    for (const auto& [a, s] : group)
      for (int i : inputs.at(a)) targets_idx.push_back(i);
    std::vector<transfer::LibraryClip> clips = of_skeleton(library, lib_of(targets_idx.front()).skeleton);
    SF_ASSIGN(auto sources, rank_sources(clips, style, group, targets_idx, inputs, hidden));
    if (k > 0) {
      const std::string& a = group.front().first;
      std::vector<std::string> keep(sources[a].begin(), sources[a].begin() + std::min<std::size_t>(k, sources[a].size()));
      std::vector<transfer::LibraryClip> kept;
      for (auto& c : clips)
        if (c.action == a || std::find(keep.begin(), keep.end(), c.action) != keep.end()) kept.push_back(c);
      clips = std::move(kept);
      sources[a] = keep;
    }
    std::vector<motion::Animation> targets;
    for (int i : targets_idx) targets.push_back(cap(i).animation);
    for (const MethodSpec& method : sh.options->methods) {
      SF_ASSIGN(auto results, fills(method, style, group, inputs, sources, clips, targets));
      std::size_t at = 0;
      for (const auto& c : group) {
        const std::vector<int>& in = inputs.at(c.first);
        std::vector<motion::Animation> cell_out;
        std::vector<transfer::ClipMetrics> cell_metrics;
        for (std::size_t n = at; n < at + in.size(); ++n) {
          cell_out.push_back(std::move(results[n].animation));
          cell_metrics.push_back(results[n].metrics);
        }
        at += in.size();
        Pending p = measure(sh, fold, half, judges.style.front(), judges.content, c, method, k, in, cell_out, cell_metrics,
                            hidden[c.first], lib_of(in.front()).motion->reference);
        p.row.source_actions = sources[c.first];
        pending.push_back(std::move(p));
      }
    }
    return {};
  }

  // One method's outputs for the group's inputs, in order: the inputs themselves
  // (identity), a real clip of the style per input (copy), or the synthesized fills.
  Result<std::vector<transfer::ClipResult>> fills(const MethodSpec& method, const std::string& style,
                                                  const std::vector<std::pair<std::string, std::string>>& group,
                                                  const std::map<std::string, std::vector<int>>& inputs,
                                                  const std::map<std::string, std::vector<std::string>>& sources,
                                                  const std::vector<transfer::LibraryClip>& clips,
                                                  const std::vector<motion::Animation>& targets) const {
    if (!method.identity && !method.copy) return synthesize(clips, sh.neutral, style, method.settings, targets);
    std::vector<transfer::ClipResult> out;
    if (method.identity) {
      for (const auto& t : targets) out.push_back({.animation = t, .usage = {}, .metrics = {}});
      return out;
    }
    // One copy per input, so the control is counted like a fill.
    for (const auto& [a, s] : group) {
      const auto src = copy_source(sources.at(a), s, clips, index_of);
      if (!src)
        return make_error(ErrorCode::not_found,
                          "the copy control of " + a + ":" + s + " has no visible '" + s + "' clip of another action");
      for (std::size_t n = 0; n < inputs.at(a).size(); ++n) out.push_back({.animation = cap(*src).animation, .usage = {}, .metrics = {}});
    }
    return out;
  }
};

// One fold, all stages. Runs on one thread (called inside the parallel loop).
FoldOutput evaluate_fold(const Shared& sh, const Fold& fold, int half) {
  FoldOutput fo;
  fo.info.protocol = sh.options->protocols.front();
  fo.info.name = fold.name;
  fo.info.half = half;
  fo.info.excluded_actions.assign(fold.excluded_actions.begin(), fold.excluded_actions.end());
  auto library = hide(sh, fold, half, fo.info);
  if (!library.ok()) {
    fo.error = library.take_error();
    return fo;
  }
  auto judges = train(sh, fold, half, fo.info);
  if (!judges.ok()) {
    fo.error = judges.take_error();
    return fo;
  }
  FoldWork work(sh, fold, half, *library, *judges);
  std::vector<std::string> styles;
  for (const auto& [a, s] : fold.cells)
    if (std::find(styles.begin(), styles.end(), s) == styles.end()) styles.push_back(s);
  for (const std::string& style : styles)
    if (auto st = work.run_style(style); !st.ok()) {
      fo.error = st.take_error();
      return fo;
    }
  judge_pending(sh, fold, judges->style, work.pending);
  for (auto& p : work.pending) fo.rows.push_back(std::move(p.row));
  return fo;
}

}  // namespace

int judge_half(const std::string& action, const std::vector<std::string>& actions) {
  std::vector<std::pair<std::string, std::string>> order;
  for (const auto& a : actions) order.push_back({sha256_hex("stylefill-judge-v1:" + a), a});
  std::sort(order.begin(), order.end());
  for (std::size_t i = 0; i < order.size(); ++i)
    if (order[i].second == action) return static_cast<int>(i % 2);
  return 0;
}

namespace {

// The config JSON of one modifier ("bw=1.5", "nofoot"): its setting's alias (setting_table()).
Result<nlohmann::json> modifier_json(const std::string& spec, const std::string& part) {
  const auto eq = part.find('=');
  const bool flag = eq == std::string::npos;
  const std::string key = part.substr(0, eq), value = flag ? "" : part.substr(eq + 1);
  const transfer::SettingSpec* s = transfer::find_setting_alias(key);
  if (!s || flag != (s->type == transfer::SettingType::boolean))
    return make_error(ErrorCode::usage, "unknown method modifier '" + part + "' in '" + spec + "' (known: " + method_modifiers() + ")");
  const std::string what = "method '" + spec + "', " + key;
  nlohmann::json v;
  switch (s->type) {
    case transfer::SettingType::boolean: v = false; break;
    case transfer::SettingType::number: { SF_ASSIGN(v, strict_number<double>(value, what)); break; }
    case transfer::SettingType::integer: { SF_ASSIGN(v, strict_number<int>(value, what)); break; }
    case transfer::SettingType::choice: v = value; break;
    case transfer::SettingType::numbers:
      if (!s->preset.empty() && value == s->preset) {
        v = s->preset_value();
        break;
      }
      v = nlohmann::json::array();
      for (const auto& w : split_on(value, '/')) {
        SF_ASSIGN(const double x, strict_number<double>(w, what));
        v.push_back(x);
      }
      break;
    case transfer::SettingType::names:
      return make_error(ErrorCode::usage, what + ": a list of names has no modifier");
  }
  nlohmann::json j;
  j[transfer::setting_pointer(*s)] = v;
  return j;
}

}  // namespace

std::string method_modifiers() {
  std::string out;
  for (const transfer::SettingSpec& s : transfer::setting_table())
    if (!s.alias.empty())
      out += (out.empty() ? "" : ", ") + std::string(s.alias) + (s.type == transfer::SettingType::boolean ? "" : "=");
  return out;
}

Result<MethodSpec> parse_method_spec(const std::string& spec) {
  MethodSpec m;
  m.name = spec;
  const auto parts = split_on(spec, '+');
  if (parts.empty()) return make_error(ErrorCode::usage, "empty method");
  if (parts[0] == "identity" || parts[0] == "copy") {
    (parts[0] == "copy" ? m.copy : m.identity) = true;
    if (parts.size() > 1) return make_error(ErrorCode::usage, parts[0] + " takes no modifiers");
    return m;
  }
  if (parts[0] != "default") {
    SF_ASSIGN(m.settings.method, transfer::parse_method(parts[0]));
  }
  for (std::size_t i = 1; i < parts.size(); ++i) {
    SF_ASSIGN(const nlohmann::json j, modifier_json(spec, parts[i]));
    SF_ASSIGN(m.settings, transfer::settings_from_json(j, "method '" + spec + "'", m.settings));
  }
  return m;
}

Result<EvalReport> run_eval(const corpus::Corpus& corpus, const EvalOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o.methods.empty()) return make_error(ErrorCode::usage, "no method to evaluate");
  if (o.protocols.empty()) return make_error(ErrorCode::usage, "no protocol to evaluate");
  const int threads = o.threads > 0 ? o.threads : omp_get_max_threads();
  SF_ASSIGN(const EvalCorpus ec, load_eval_corpus(corpus, o.families, threads));
  const std::string& neutral = ec.neutral;
  const std::vector<library::CapturedClip>& captured = ec.captured;
  Shared sh;
  sh.options = &o;
  sh.neutral = neutral;
  sh.source = corpus.path();
  sh.captured = &captured;
  for (const auto& m : o.methods)
    if (!m.identity && !m.copy) sh.motion = m.settings.motion;
  for (const auto& m : o.methods)
    if (!m.identity && !m.copy && (m.settings.motion.up_axis != sh.motion.up_axis ||
                        m.settings.motion.rotations != sh.motion.rotations))
      return make_error(ErrorCode::usage, "the methods of one evaluation must share their DOF settings");
  sh.features = ec.features;
  sh.neutral_mean = ec.neutral_mean;

  EvalReport rep;
  rep.neutral = neutral;
  rep.styles = ec.styles;
  rep.actions = ec.actions;
  rep.families = ec.families;
  for (const auto& a : rep.actions) sh.half[a] = judge_half(a, rep.actions);
  sh.family = rep.families;
  const std::vector<std::pair<std::string, std::string>>& evaluable = ec.evaluable;
  rep.split = ec.split;
  sh.split = rep.split;
  std::vector<std::pair<std::string, std::string>> cells = o.cells.empty() ? evaluable : o.cells;
  for (const auto& c : cells)
    if (std::find(evaluable.begin(), evaluable.end(), c) == evaluable.end())
      return make_error(ErrorCode::usage, "cell " + c.first + ":" + c.second + " cannot be held out (it needs real clips, and '" +
                                              neutral + "' clips of its action)");
  sh.ks = {0};
  for (int k : o.restricted_k)
    if (k > 0) sh.ks.push_back(k);

  for (Protocol protocol : o.protocols) {
    EvalOptions one = o;
    one.protocols = {protocol};
    Shared shp = sh;
    shp.options = &one;
    const std::vector<Fold> folds = make_folds(protocol, cells, rep.families);
    // The largest folds first, so the threads finish together; results in fold order.
    std::vector<int> order(folds.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return folds[a].cells.size() > folds[b].cells.size(); });
    const int halves = o.disjoint_judges ? 2 : 1;
    std::vector<FoldOutput> out(folds.size() * halves);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int k = 0; k < static_cast<int>(order.size()) * halves; ++k) {
      const int f = order[k / halves], h = k % halves;
      out[static_cast<std::size_t>(f) * halves + h] = evaluate_fold(shp, folds[f], o.disjoint_judges ? h : -1);
    }
    for (auto& f : out) {
      if (f.error) return *f.error;
      rep.folds.push_back(std::move(f.info));
      for (auto& r : f.rows) rep.rows.push_back(std::move(r));
    }
  }
  std::vector<transfer::LibraryClip> all_clips;
  {
    SF_ASSIGN(all_clips, library::build_library(captured, sh.motion, sh.neutral, {}, corpus.path()));
  }
  rep.table1 = table1(all_clips, neutral);
  nlohmann::json methods = nlohmann::json::array();
  for (const auto& m : o.methods)
    methods.push_back({{"name", m.name}, {"settings", m.identity || m.copy ? nlohmann::json() : transfer::to_json(m.settings)}});
  nlohmann::json protocols = nlohmann::json::array();
  for (Protocol p : o.protocols) protocols.push_back(to_string(p));
  rep.config = {{"methods", methods},     {"cells", cells.size()}, {"restricted_k", sh.ks},
                {"threads", threads},     {"protocols", protocols}, {"families_spec", o.families},
                {"disjoint_judges", o.disjoint_judges}};
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace stylefill::eval
