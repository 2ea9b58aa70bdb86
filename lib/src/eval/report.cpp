#include "stylefill/eval/report.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

#include "stylefill/base/fs.hpp"
#include "stylefill/eval/content_judge.hpp"
#include "stylefill/eval/bar_chart.hpp"
#include "stylefill/generated/version.hpp"

namespace stylefill::eval {

namespace {
std::string pct(double v) { return percent_text(v); }
std::string num(double v, int prec = 3) {
  std::ostringstream s;
  s << std::setprecision(prec) << v;
  return s.str();
}
bool in_scope(const CellResult& r, const SummaryScope& sc) {
  return r.protocol == sc.protocol && r.restricted_k == sc.restricted_k && (!sc.split || r.split == *sc.split);
}
const JudgeScore* score_of(const CellResult& r, const std::string& judge) {
  for (const auto& j : r.judges)
    if (j.judge == judge) return &j;
  return nullptr;
}
std::vector<Protocol> protocols_of(const EvalReport& rep) {
  std::vector<Protocol> out;
  for (const auto& r : rep.rows)
    if (std::find(out.begin(), out.end(), r.protocol) == out.end()) out.push_back(r.protocol);
  return out;
}
std::vector<std::string> methods_of(const EvalReport& rep) {
  std::vector<std::string> out;
  for (const auto& r : rep.rows)
    if (std::find(out.begin(), out.end(), r.method) == out.end()) out.push_back(r.method);
  return out;
}
}  // namespace

double sign_test_p(int won, int lost) {
  const int n = won + lost, m = std::min(won, lost);
  if (n == 0) return 1.0;
  // Σ_{i ≤ m} C(n, i) by C(n, i+1) = C(n, i)·(n−i)/(i+1), then times 2^-n: arithmetic
  // only, so the same bits on every CPU. The sum is kept as tail·2^e and rescaled by
  // 2^-900 (exact) before it could overflow, so any n works.
  double term = 1, tail = 0;
  int e = -n;
  for (int i = 0; i <= m; ++i) {
    tail += term;
    term = term * (n - i) / (i + 1);
    if (term > 0x1p900) {
      term = std::ldexp(term, -900);
      tail = std::ldexp(tail, -900);
      e += 900;
    }
  }
  return std::min(1.0, 2 * std::ldexp(tail, e));
}

std::vector<MethodSummary> summarize(const EvalReport& rep, const SummaryScope& sc) {
  std::vector<MethodSummary> out;
  for (const auto& m : methods_of(rep)) {
    MethodSummary s;
    s.method = m;
    int synth = 0, hit = 0, real = 0, real_hit = 0, id = 0, id_hit = 0, c_hit = 0, c_real = 0, c_id = 0;
    std::vector<double> ratios;
    for (const auto& r : rep.rows) {
      if (r.method != m || !in_scope(r, sc)) continue;
      const JudgeScore* j = score_of(r, sc.judge);
      if (!j) continue;
      ++s.cells;
      synth += r.synth, hit += j->synth_hit, real += r.real, real_hit += j->real_hit, id += r.identity,
          id_hit += j->identity_hit;
      ratios.push_back(r.distance_ratio);
      s.npss += r.npss, s.dtw_error += r.dtw_error, s.dtw_percent += r.dtw_percent;
      s.skate_input += r.skate_input, s.skate_output += r.skate_output, s.skate_real += r.skate_real;
      s.skate_own += r.skate_own;
      s.jerk_output += r.jerk_output, s.jerk_real += r.jerk_real, s.jerk_input += r.jerk_input;
      s.low_foot_input += r.low_foot_input, s.low_foot_output += r.low_foot_output, s.low_foot_real += r.low_foot_real;
      s.hover += r.hover;
      c_hit += r.content_hit, c_real += r.content_real_hit, c_id += r.content_identity_hit;
      s.root_deviation = std::max(s.root_deviation, r.root_deviation);
      s.bone_deviation = std::max(s.bone_deviation, r.bone_deviation);
      s.non_finite += r.non_finite;
    }
    if (!s.cells) continue;
    const double n = s.cells;
    s.recognition = synth ? double(hit) / synth : 0;
    s.recognition_real = real ? double(real_hit) / real : 0;
    s.recognition_identity = id ? double(id_hit) / id : 0;
    std::sort(ratios.begin(), ratios.end());
    s.distance_ratio_median = ratios[ratios.size() / 2];
    s.npss /= n, s.dtw_error /= n, s.dtw_percent /= n, s.skate_input /= n, s.skate_output /= n, s.skate_real /= n;
    s.skate_own /= n;
    s.jerk_output /= n, s.jerk_real /= n, s.jerk_input /= n;
    s.low_foot_input /= n, s.low_foot_output /= n, s.low_foot_real /= n, s.hover /= n;
    s.content = synth ? double(c_hit) / synth : 0;
    s.content_real = real ? double(c_real) / real : 0;
    s.content_identity = id ? double(c_id) / id : 0;
    s.keeps_action = s.content >= kContentKeep * s.content_identity;
    out.push_back(s);
  }
  return out;
}

WinLoss compare(const EvalReport& rep, const SummaryScope& sc, const std::string& a, const std::string& b) {
  // Per cell (both halves of disjoint judges together).
  auto rates = [&](const std::string& m) {
    std::map<std::pair<std::string, std::string>, std::pair<int, int>> out;
    for (const auto& r : rep.rows)
      if (r.method == m && in_scope(r, sc))
        if (const JudgeScore* j = score_of(r, sc.judge)) {
          out[{r.action, r.style}].first += j->synth_hit;
          out[{r.action, r.style}].second += r.synth;
        }
    return out;
  };
  const auto ra_all = rates(a), rb_all = rates(b);
  WinLoss wl;
  for (const auto& [cell, hits] : ra_all) {
    const auto it = rb_all.find(cell);
    if (it == rb_all.end() || !hits.second || !it->second.second) continue;
    const double ra = double(hits.first) / hits.second, rb = double(it->second.first) / it->second.second;
    wl.won += ra > rb;
    wl.lost += ra < rb;
  }
  wl.p = sign_test_p(wl.won, wl.lost);
  return wl;
}

nlohmann::json to_json(const EvalReport& rep) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : rep.rows) {
    nlohmann::json judges = nlohmann::json::object();
    for (const auto& j : r.judges) {
      nlohmann::json clips = nlohmann::json::array();
      for (const auto& v : j.synth) clips.push_back({{"predicted", v.predicted}, {"hit", v.predicted == r.style}, {"margin", v.margin}});
      judges[j.judge] = {{"synth_hit", j.synth_hit}, {"real_hit", j.real_hit}, {"identity_hit", j.identity_hit}, {"clips", clips}};
    }
    rows.push_back({{"protocol", to_string(r.protocol)}, {"split", to_string(r.split)}, {"fold", r.fold},
                    {"family", r.family}, {"action", r.action}, {"style", r.style}, {"method", r.method},
                    {"restricted_k", r.restricted_k}, {"half", r.half}, {"synth", r.synth}, {"synth_hit", r.synth_hit},
                    {"hit", r.synth > 0 && 2 * r.synth_hit >= r.synth}, {"real", r.real}, {"real_hit", r.real_hit},
                    {"identity", r.identity}, {"identity_hit", r.identity_hit}, {"predicted", r.predicted},
                    {"judges", judges}, {"distance_ratio", r.distance_ratio}, {"npss", r.npss},
                    {"dtw_error", r.dtw_error}, {"dtw_percent_height", r.dtw_percent}, {"skate_input", r.skate_input},
                    {"skate_output", r.skate_output}, {"skate_own", r.skate_own}, {"skate_real", r.skate_real}, {"jerk_input", r.jerk_input},
                    {"jerk_output", r.jerk_output}, {"jerk_real", r.jerk_real}, {"root_deviation", r.root_deviation},
                    {"bone_deviation", r.bone_deviation}, {"non_finite", r.non_finite},
                    {"content_hit", r.content_hit}, {"content_real_hit", r.content_real_hit},
                    {"content_identity_hit", r.content_identity_hit}, {"low_foot_input", r.low_foot_input},
                    {"low_foot_output", r.low_foot_output}, {"low_foot_real", r.low_foot_real}, {"hover", r.hover},
                    {"source_actions", r.source_actions}, {"synth_digest", r.synth_digest}});
  }
  // Summaries: the headline judge for every protocol, split and k ("summary", which
  // the HTML report shows); every judge in "robustness".
  nlohmann::json summary = nlohmann::json::array(), robustness = nlohmann::json::array();
  std::set<int> ks;
  for (const auto& r : rep.rows) ks.insert(r.restricted_k);
  for (Protocol p : protocols_of(rep))
    for (const std::optional<Split> split : {std::optional<Split>(Split::test), std::optional<Split>(Split::dev), std::optional<Split>()})
      for (int k : ks)
        for (const auto& judge : judges()) {
          const SummaryScope sc{p, split, k, judge.name};
          for (const auto& s : summarize(rep, sc)) {
            nlohmann::json j = {{"protocol", to_string(p)}, {"split", split ? to_string(*split) : "all"},
                                {"judge", judge.name}, {"method", s.method}, {"restricted_k", k}, {"cells", s.cells},
                                {"recognition", s.recognition}, {"recognition_real", s.recognition_real},
                                {"recognition_identity", s.recognition_identity},
                                {"distance_ratio_median", s.distance_ratio_median}, {"npss", s.npss},
                                {"dtw_error", s.dtw_error}, {"dtw_percent_height", s.dtw_percent},
                                {"skate_input", s.skate_input}, {"skate_output", s.skate_output}, {"skate_own", s.skate_own},
                                {"skate_real", s.skate_real}, {"jerk_output", s.jerk_output}, {"jerk_real", s.jerk_real},
                                {"root_deviation_max", s.root_deviation}, {"bone_deviation_max", s.bone_deviation},
                                {"non_finite", s.non_finite}, {"content", s.content},
                                {"content_real", s.content_real}, {"content_identity", s.content_identity},
                                {"keeps_action", s.keeps_action}, {"jerk_input", s.jerk_input},
                                {"low_foot_input", s.low_foot_input}, {"low_foot_output", s.low_foot_output},
                                {"low_foot_real", s.low_foot_real}, {"hover", s.hover}};
            (judge.name == judges().front().name ? summary : robustness).push_back(std::move(j));
          }
        }
  nlohmann::json folds = nlohmann::json::array();
  for (const auto& f : rep.folds)
    folds.push_back({{"protocol", to_string(f.protocol)}, {"name", f.name}, {"half", f.half}, {"excluded_actions", f.excluded_actions},
                     {"hidden_clips", f.hidden_clips}, {"library_clips", f.library_clips}, {"judge_clips", f.judge_clips},
                     {"judge_digest", f.judge_digest}, {"reference_digest", f.reference_digest},
                     {"ridge_weights", f.ridge_weights}});
  nlohmann::json split = nlohmann::json::object();
  for (const auto& [family, s] : rep.split) split[family] = to_string(s);
  return {{"tool", {{"name", kToolName}, {"version", kVersion}, {"git_commit", kGitCommit}}},
          {"neutral", rep.neutral}, {"styles", rep.styles}, {"actions", rep.actions}, {"families", rep.families},
          {"split", split}, {"config", rep.config}, {"seconds", rep.seconds}, {"summary", summary},
          {"robustness", robustness}, {"folds", folds}, {"rows", rows}, {"table1", rep.table1}};
}

namespace {

// The report's opening: the tool, the protocols, the split, the judges and the columns.
void markdown_preamble(const EvalReport& rep, const std::vector<Protocol>& protocols, const std::vector<std::string>& methods,
                       std::ostringstream& md) {
  std::map<Split, std::vector<std::string>> families_of;
  std::map<Split, int> cells_of;
  for (const auto& [family, s] : rep.split) families_of[s].push_back(family);
  if (!protocols.empty())
    for (const auto& r : rep.rows)
      if (r.protocol == protocols.front() && r.method == methods.front() && r.restricted_k == 0) ++cells_of[r.split];
  auto join = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
    return s;
  };
  md << "# stylefill evaluation\n\n"
     << "Tool " << kVersion << " (" << kGitCommit << "), neutral style `" << rep.neutral << "`, " << num(rep.seconds, 3)
     << " s.\n\n"
     << "**Protocols.** *cell*: each (action, style) cell is hidden alone. *action*: every styled clip of the action "
        "is hidden (an action captured only in neutral, the real use). *family*: every styled clip of the action's "
        "family is hidden (actions named alike up to the first `-` go together), the situation of a corpus's "
        "missing cells that have no styled relative. Hidden clips reach nothing: not the synthesis, not the rotation "
        "reference, not the judges' training or standardisation; in the action and family protocols the judges see "
        "no clip of the hidden actions at all.\n\n"
     << "**Split** (by family, fixed by a rule on names and cell counts, never on scores; see `eval/protocol.hpp`): "
     << "dev = " << join(families_of[Split::dev]) << " (" << cells_of[Split::dev] << " cells); test = "
     << join(families_of[Split::test]) << " (" << cells_of[Split::test] << " cells). Settings are chosen on dev; "
        "the headline is test.\n\n"
     << "**Judges.** Style classifiers trained on real clips only, on time-domain features: root-relative posture "
        "in the root's heading frame and its spread, joint speeds, extents (all / skeleton height), and each joint's "
        "mean local rotation and angular speed. Every clip set is read centred on its own action's mean over "
        "styles (the training actions' real clips on theirs, a hidden action's real clips on theirs, a method's "
        "fills on the mean of its fills of the action), so what is left is how the styles differ. *ridge* "
        "(headline): one-vs-rest ridge on every feature, its weight chosen by leave-one-family-out "
        "cross-validation on its own training clips. Robustness: *ridge-posture* (mean posture and rotation "
        "features), *ridge-dynamics* (spread, speed and angular-speed features), *knn* (5 nearest neighbours, "
        "every feature). *real* is a judge's rate on the hidden real clips: how well the instrument sees real "
        "style, beside every method. *identity* is the unmodified neutral input: every fill of the action is the "
        "same clip, so it reads as chance.\n\n"
     << "**Copy control and content judge.** *copy* is a fill that is another action's real clip of the cell's "
        "style (the nearest source by skeletal power): a style judge trained on the sources recognizes it, so "
        "recognition alone would reward copying. The *content judge* reads which action a clip performs (nearest "
        "neutral prototype, features scaled by how much styles move them; `eval/content_judge.hpp`). A method "
        "*keeps its action* when its fills read as their own action at least 0.9× as often as the unchanged "
        "input does; the copy control must fail that. *content real* is the rate on the hidden real clips.\n\n"
     << (rep.config.value("disjoint_judges", false)
             ? "**Disjoint judges.** The visible actions are split in two halves by a rule on names "
               "(`eval::judge_half`); every fold runs twice, with one half as the only style sources and judges "
               "trained on the other half alone, then the other way round. No judge has seen a clip the style was "
               "taken from. Counts below add both halves.\n\n"
             : "")
     << "**Other columns.** Distance ratio: d(synthesized, real) / d(neutral, real) in the headline judge's "
        "standardized space (< 1: moved toward the real style). NPSS: power-spectrum similarity to the real clip. "
        "DTW error: root-relative joint position error after DTW alignment. Skate: planted-foot speed, heights/s: input, output on the input's contacts (what the "
        "foot cleanup pins), output on its own contacts (what a viewer sees; real clips are measured so). "
        "Jerk: heights/s³. Low-foot speed: on each clip's own frames, wherever a foot is within 3% of the "
        "height above the clip's lowest foot point, its horizontal speed (heights/s), with no contact detection a "
        "cleanup could pin. Hover: the output's foot height above the input's on the input's contacts (heights).\n";
}

// One protocol's headline table: every method's figures, test and dev.
void markdown_protocol_table(const EvalReport& rep, Protocol p, std::ostringstream& md) {
  md << "\n## Protocol " << to_string(p) << "\n\n"
     << "| method | **test** | dev | real test / dev | identity | content test / dev (input) | keeps action | "
        "jerk out (real) | low-foot speed out (real, input) | hover | distance ratio (test, median) | "
        "NPSS | DTW error (cm / % height) | skate in → out, own contacts (real) | root dev | bone dev | NaN |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  const auto test = summarize(rep, {p, Split::test, 0, "ridge"});
  const auto dev = summarize(rep, {p, Split::dev, 0, "ridge"});
  for (const auto& s : test) {
    const auto d = std::find_if(dev.begin(), dev.end(), [&](const auto& x) { return x.method == s.method; });
    md << "| " << s.method << " | **" << pct(s.recognition) << "** | " << (d != dev.end() ? pct(d->recognition) : "—")
       << " | " << pct(s.recognition_real) << " / " << (d != dev.end() ? pct(d->recognition_real) : "—") << " | "
       << pct(s.recognition_identity) << " | " << pct(s.content) << " / "
       << (d != dev.end() ? pct(d->content) : "—") << " (" << pct(s.content_identity) << ") | "
       << (s.keeps_action && (d == dev.end() || d->keeps_action) ? "yes" : "**no**") << " | " << num(s.jerk_output)
       << " (" << num(s.jerk_real) << ") | " << num(s.low_foot_output) << " (" << num(s.low_foot_real) << ", "
       << num(s.low_foot_input) << ") | " << num(s.hover) << " | " << num(s.distance_ratio_median) << " | "
       << num(s.npss) << " | " << num(s.dtw_error) << " / " << num(s.dtw_percent) << "% | " << num(s.skate_input)
       << " → " << num(s.skate_output) << ", " << num(s.skate_own) << " (" << num(s.skate_real) << ") | "
       << num(s.root_deviation) << " | " << num(s.bone_deviation) << " | " << s.non_finite << " |\n";
  }
}

// Robustness: every judge, both splits, with the real clips' rate as the ceiling.
void markdown_robustness(const EvalReport& rep, Protocol p, const std::vector<std::string>& methods, std::ostringstream& md) {
  md << "\n### Robustness (" << to_string(p) << "): recognition per judge, test / dev\n\n| method |";
  for (const auto& j : judges()) md << " " << j.name << " |";
  md << "\n|---|";
  for (std::size_t i = 0; i < judges().size(); ++i) md << "---|";
  md << "\n";
  for (const std::string& m : methods) {
    md << "| " << m << " |";
    for (const auto& j : judges()) {
      std::string t = "—", d = "—";
      for (const auto& s : summarize(rep, {p, Split::test, 0, j.name}))
        if (s.method == m) t = pct(s.recognition);
      for (const auto& s : summarize(rep, {p, Split::dev, 0, j.name}))
        if (s.method == m) d = pct(s.recognition);
      md << " " << t << " / " << d << " |";
    }
    md << "\n";
  }
  md << "| *real (ceiling)* |";
  for (const auto& j : judges()) {
    const auto t = summarize(rep, {p, Split::test, 0, j.name}), d = summarize(rep, {p, Split::dev, 0, j.name});
    md << " " << (t.empty() ? "—" : pct(t.front().recognition_real)) << " / "
       << (d.empty() ? "—" : pct(d.front().recognition_real)) << " |";
  }
  md << "\n";
}

// Cells won and lost against the first transfer method listed (the baseline).
void markdown_won_lost(const EvalReport& rep, Protocol p, const std::vector<std::string>& methods, std::ostringstream& md) {
  const auto base = std::find_if(methods.begin(), methods.end(), [](const std::string& m) { return m != "identity"; });
  if (base != methods.end() && methods.size() > 2) {
    md << "\n### Cells won / lost against `" << *base << "` (" << to_string(p)
       << ", headline judge; sign-test p)\n\n| method | test | dev |\n|---|---|---|\n";
    for (const std::string& m : methods) {
      if (m == *base || m == "identity") continue;
      const WinLoss t = compare(rep, {p, Split::test, 0, "ridge"}, m, *base);
      const WinLoss d = compare(rep, {p, Split::dev, 0, "ridge"}, m, *base);
      md << "| " << m << " | " << t.won << " W / " << t.lost << " L (p = " << num(t.p, 2) << ") | " << d.won
         << " W / " << d.lost << " L (p = " << num(d.p, 2) << ") |\n";
    }
  }
}

// Restricted databases (--restricted): recognition with only the k nearest sources.
void markdown_restricted(const EvalReport& rep, Protocol p, const std::vector<std::string>& methods, std::ostringstream& md) {
  std::set<int> ks;
  for (const auto& r : rep.rows)
    if (r.protocol == p) ks.insert(r.restricted_k);
  if (ks.size() > 1) {
    md << "\n### Restricted databases (" << to_string(p)
       << ", test): only the k source actions nearest in skeletal power\n\n| method |";
    for (int k : ks) md << " " << (k ? "k = " + std::to_string(k) : std::string("all")) << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < ks.size(); ++i) md << "---|";
    md << "\n";
    for (const std::string& m : methods) {
      md << "| " << m << " |";
      for (int k : ks)
        for (const auto& s : summarize(rep, {p, Split::test, k, "ridge"}))
          if (s.method == m) md << " " << pct(s.recognition) << " (real " << pct(s.recognition_real) << ") |";
      md << "\n";
    }
  }
}

// Per style: the real clips' rate and every method's, on the strictest protocol's test split.
void markdown_per_style(const EvalReport& rep, Protocol strict, const std::vector<MethodSummary>& sum, std::ostringstream& md) {
  md << "\n## Recognition per style (" << to_string(strict) << ", test)\n\n![recognition per style](recognition.svg)\n\n| style | real |";
  for (const auto& s : sum) md << " " << s.method << " |";
  md << "\n|---|---|";
  for (std::size_t i = 0; i < sum.size(); ++i) md << "---|";
  md << "\n";
  for (const auto& style : rep.styles) {
    if (style == rep.neutral) continue;
    int real = 0, real_hit = 0;
    std::map<std::string, std::pair<int, int>> per;
    for (const auto& r : rep.rows) {
      if (r.style != style || !in_scope(r, {strict, Split::test, 0, "ridge"})) continue;
      per[r.method].first += r.synth_hit;
      per[r.method].second += r.synth;
      if (r.method == sum.front().method) real += r.real, real_hit += r.real_hit;
    }
    md << "| " << style << " | " << pct(real ? double(real_hit) / real : 0) << " |";
    for (const auto& s : sum)
      md << " " << pct(per[s.method].second ? double(per[s.method].first) / per[s.method].second : 0) << " |";
    md << "\n";
  }
}

// The confusion matrix of the method recognized best (identity aside).
void markdown_confusion(const EvalReport& rep, Protocol strict, const std::vector<MethodSummary>& sum, std::ostringstream& md) {
  const MethodSummary* best = nullptr;
  for (const auto& s : sum)
    if (s.method != "identity" && (!best || s.recognition > best->recognition)) best = &s;
  if (best) {
    md << "\n## Confusion matrix: " << best->method << " (" << to_string(strict)
       << ", test; rows: target style, columns: recognized as)\n\n| |";
    for (const auto& s : rep.styles) md << " " << s << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < rep.styles.size(); ++i) md << "---|";
    md << "\n";
    for (const auto& t : rep.styles) {
      if (t == rep.neutral) continue;
      std::map<std::string, int> c;
      int n = 0;
      for (const auto& r : rep.rows)
        if (r.method == best->method && r.style == t && in_scope(r, {strict, Split::test, 0, "ridge"}))
          for (const auto& p : r.predicted) ++c[p], ++n;
      md << "| **" << t << "** |";
      for (const auto& s : rep.styles) md << " " << (c[s] ? pct(double(c[s]) / n) : std::string("·")) << " |";
      md << "\n";
    }
  }
}

// The folds per protocol, and Table 1 when it was run.
void markdown_folds_and_table1(const EvalReport& rep, const std::vector<Protocol>& protocols, std::ostringstream& md) {
  md << "\n## Folds\n\n| protocol | folds | hidden clips per fold (max) | judge training clips (min) |\n|---|---|---|---|\n";
  for (Protocol p : protocols) {
    int n = 0, hidden = 0, judge = 1 << 30;
    for (const auto& f : rep.folds)
      if (f.protocol == p) ++n, hidden = std::max(hidden, f.hidden_clips), judge = std::min(judge, f.judge_clips);
    md << "| " << to_string(p) << " | " << n << " | " << hidden << " | " << judge << " |\n";
  }
  if (rep.table1.contains("rows")) {
    md << "\n## Table 1: action classification by skeletal power (Eq. 6)\n\nColumns: the actions whose neutral clips "
          "form the database. Cell: top classified action and the share of the row's clips classified so.\n\n| action |";
    for (const auto& c : rep.table1["columns"]) md << " " << c.get<std::string>() << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < rep.table1["columns"].size(); ++i) md << "---|";
    md << "\n";
    for (const auto& row : rep.table1["rows"]) {
      md << "| " << row["action"].get<std::string>() << " |";
      for (const auto& c : row["cells"]) md << " " << c["top"].get<std::string>() << " " << pct(c["share"].get<double>()) << " |";
      md << "\n";
    }
  }
}

}  // namespace

std::string to_markdown(const EvalReport& rep) {
  std::ostringstream md;
  const auto protocols = protocols_of(rep);
  const auto methods = methods_of(rep);
  markdown_preamble(rep, protocols, methods, md);
  for (Protocol p : protocols) {
    markdown_protocol_table(rep, p, md);
    markdown_robustness(rep, p, methods, md);
    markdown_won_lost(rep, p, methods, md);
    markdown_restricted(rep, p, methods, md);
  }
  // Per style and the confusion matrix: the strictest protocol, test split.
  const Protocol strict = std::find(protocols.begin(), protocols.end(), Protocol::family) != protocols.end()
                              ? Protocol::family
                              : (protocols.empty() ? Protocol::family : protocols.back());
  const auto sum = summarize(rep, {strict, Split::test, 0, "ridge"});
  markdown_per_style(rep, strict, sum, md);
  markdown_confusion(rep, strict, sum, md);
  markdown_folds_and_table1(rep, protocols, md);
  return md.str();
}

std::string recognition_svg(const EvalReport& rep) {
  const auto protocols = protocols_of(rep);
  const Protocol strict = std::find(protocols.begin(), protocols.end(), Protocol::family) != protocols.end()
                              ? Protocol::family
                              : (protocols.empty() ? Protocol::family : protocols.back());
  const SummaryScope scope{strict, Split::test, 0, "ridge"};
  const auto sum = summarize(rep, scope);
  std::vector<std::string> styles;
  for (const auto& s : rep.styles)
    if (s != rep.neutral) styles.push_back(s);
  BarChart chart;
  chart.title = to_string(strict) + " protocol, test split";
  chart.groups = styles;
  chart.series = {"real"};
  for (const auto& s : sum) chart.series.push_back(s.method);
  for (const auto& style : styles) {
    std::map<std::string, std::pair<int, int>> per;
    for (const auto& r : rep.rows) {
      if (r.style != style || !in_scope(r, scope)) continue;
      per[r.method].first += r.synth_hit, per[r.method].second += r.synth;
      if (!sum.empty() && r.method == sum.front().method) per["real"].first += r.real_hit, per["real"].second += r.real;
    }
    std::vector<double> v;
    for (const auto& name : chart.series) v.push_back(per[name].second ? double(per[name].first) / per[name].second : 0.0);
    chart.values.push_back(std::move(v));
  }
  return bar_chart_svg(chart);
}

Status write_report(const EvalReport& rep, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return make_error(ErrorCode::io, "cannot create folder: " + ec.message(), dir);
  SF_TRY(write_file_atomic(dir + "/eval.json", to_json(rep).dump(1) + "\n"));
  SF_TRY(write_file_atomic(dir + "/recognition.svg", recognition_svg(rep)));
  return write_file_atomic(dir + "/index.md", to_markdown(rep));
}

}  // namespace stylefill::eval
