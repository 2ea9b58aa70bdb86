#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "stylefill/base/fs.hpp"
#include "stylefill/eval/bar_chart.hpp"
#include "stylefill/eval/heterogeneous.hpp"
#include "stylefill/eval/judge.hpp"
#include "stylefill/eval/report.hpp"
#include "stylefill/generated/version.hpp"

namespace stylefill::eval {

namespace {


double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

bool hit(const std::map<std::string, Verdict>& v, const std::string& judge, const std::string& style) {
  const auto it = v.find(judge);
  return it != v.end() && it->second.predicted == style;
}

// One method in one split: rates per judge and segment, and the other columns.
struct Summary {
  int items = 0;
  std::map<std::string, std::array<int, 2>> hits;  // judge -> per segment
  std::map<std::string, int> both;                 // judge -> both segments hit
  std::array<std::vector<double>, 2> ratios;
  double jerk = 0, jerk_truth = 0, skate = 0;  // sums
  std::array<WinLoss, 2> vs_core;              // headline judge, per segment
};

Summary hetero_summary(const HeterogeneousReport& rep, const std::string& method, Split split) {
  Summary s;
  std::map<std::tuple<std::string, std::string, std::string>, const HeterogeneousItem*> core;
  for (const auto& i : rep.items)
    if (i.method == "core" && i.split == split) core[{i.first, i.second, i.style}] = &i;
  for (const auto& i : rep.items) {
    if (i.method != method || i.split != split) continue;
    ++s.items;
    for (const auto& spec : judges()) {
      auto& h = s.hits[spec.name];
      const bool h0 = hit(i.segment[0].verdict, spec.name, i.style), h1 = hit(i.segment[1].verdict, spec.name, i.style);
      h[0] += h0;
      h[1] += h1;
      s.both[spec.name] += h0 && h1;
    }
    for (int k = 0; k < 2; ++k) s.ratios[k].push_back(i.segment[k].distance_ratio);
    s.jerk += i.jerk;
    s.jerk_truth += i.jerk_truth;
    s.skate += i.skate_out;
    if (const auto it = core.find({i.first, i.second, i.style}); it != core.end() && method != "core") {
      const std::string& head = judges().front().name;
      for (int k = 0; k < 2; ++k) {
        const bool m = hit(i.segment[k].verdict, head, i.style), c = hit(it->second->segment[k].verdict, head, i.style);
        s.vs_core[k].won += m && !c;
        s.vs_core[k].lost += c && !m;
      }
    }
  }
  for (auto& wl : s.vs_core) wl.p = sign_test_p(wl.won, wl.lost);
  return s;
}

// The truth's rates per judge and segment in one split.
std::map<std::string, std::array<int, 2>> truth_hits(const HeterogeneousReport& rep, Split split, int* n) {
  std::map<std::string, std::array<int, 2>> h;
  *n = 0;
  for (const auto& t : rep.truths) {
    if (t.split != split) continue;
    ++*n;
    for (const auto& spec : judges())
      for (int k = 0; k < 2; ++k) h[spec.name][k] += hit(t.verdict[k], spec.name, t.style);
  }
  return h;
}

std::vector<std::string> method_names(const HeterogeneousReport& rep) {
  std::vector<std::string> out;
  for (const auto& i : rep.items)
    if (std::find(out.begin(), out.end(), i.method) == out.end()) out.push_back(i.method);
  return out;
}

nlohmann::json verdicts_json(const std::map<std::string, Verdict>& v) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [judge, x] : v) j[judge] = {{"predicted", x.predicted}, {"margin", x.margin}};
  return j;
}

}  // namespace

nlohmann::json to_json(const HeterogeneousReport& rep) {
  nlohmann::json j;
  j["tool"] = {{"name", kToolName}, {"version", kVersion}, {"commit", kGitCommit}};
  j["config"] = rep.config;
  j["seconds"] = rep.seconds;
  j["neutral"] = rep.neutral;
  for (Split split : {Split::test, Split::dev}) {
    nlohmann::json per = nlohmann::json::object();
    for (const std::string& m : method_names(rep)) {
      const Summary s = hetero_summary(rep, m, split);
      if (s.items == 0) continue;
      nlohmann::json judges_j = nlohmann::json::object();
      for (const auto& [judge, h] : s.hits)
        judges_j[judge] = {{"first", double(h[0]) / s.items},
                           {"second", double(h[1]) / s.items},
                           {"both", double(s.both.at(judge)) / s.items}};
      per[m] = {{"items", s.items},
                {"recognition", judges_j},
                {"distance_ratio_median", {median_of(s.ratios[0]), median_of(s.ratios[1])}},
                {"jerk", s.jerk / s.items},
                {"jerk_truth", s.jerk_truth / s.items},
                {"skate_out", s.skate / s.items}};
    }
    int n = 0;
    const auto th = truth_hits(rep, split, &n);
    nlohmann::json truth = nlohmann::json::object();
    for (const auto& [judge, h] : th)
      truth[judge] = {{"first", n ? double(h[0]) / n : 0.0}, {"second", n ? double(h[1]) / n : 0.0}};
    j["summary"][to_string(split)] = {{"methods", per}, {"truth", truth}, {"items", n}};
  }
  j["items"] = nlohmann::json::array();
  for (const auto& i : rep.items)
    j["items"].push_back({{"first", i.first},
                          {"second", i.second},
                          {"style", i.style},
                          {"method", i.method},
                          {"split", to_string(i.split)},
                          {"frames", i.frames},
                          {"segments",
                           {{{"verdicts", verdicts_json(i.segment[0].verdict)}, {"distance_ratio", i.segment[0].distance_ratio}},
                            {{"verdicts", verdicts_json(i.segment[1].verdict)}, {"distance_ratio", i.segment[1].distance_ratio}}}},
                          {"jerk", i.jerk},
                          {"jerk_truth", i.jerk_truth},
                          {"skate_out", i.skate_out},
                          {"output_digest", i.output_digest}});
  j["truths"] = nlohmann::json::array();
  for (const auto& t : rep.truths)
    j["truths"].push_back({{"first", t.first},
                           {"second", t.second},
                           {"style", t.style},
                           {"split", to_string(t.split)},
                           {"segments", {verdicts_json(t.verdict[0]), verdicts_json(t.verdict[1])}}});
  return j;
}

std::string to_markdown(const HeterogeneousReport& rep) {
  std::ostringstream md;
  md << "# Heterogeneous clips: per-segment recognition\n\n";
  md << "Tool " << kVersion << " (" << kGitCommit << "), neutral style `" << rep.neutral << "`, "
     << fixed_text(rep.seconds, 0) << " s.\n\n";
  const double cf = rep.config.value("crossfade_seconds", 0.0);
  md << "**What is measured.** Two neutral clips of actions from different families are joined with a "
     << fixed_text(cf, 2)
     << " s crossfade (the second moved on the floor to start where the first ends) and stylized as one clip. "
        "The hidden truth is the same two actions captured in the target style, joined the same way. Each "
        "segment (the first action's frames before the overlap, the second's after it) is judged on its own, "
        "as a clip of its own action. Every styled clip of both families is hidden from the synthesis, the "
        "rotation reference and the judges (the family protocol). Pairs follow a rule on names (different "
        "families, same split); each cell's longest take is used. *first* / *second*: the segment is "
        "recognized as the target style; *both*: both are. *identity* is the joined neutral input, measured.";
  if (rep.config.value("segment_reference", false))
    md << " Rows marked *" << kApartSuffix
       << "* stylize the two neutral clips separately and join the outputs the same way: a reference that is told "
          "where the join is, not a method. Its distance to the method's own row is what fitting each segment "
          "separately could gain.";
  md << "\n\n";
  md << "Pairs (split; frames scored in the first + second segment of the input): ";
  for (std::size_t p = 0; p < rep.pairs.size(); ++p) {
    md << (p ? ", " : "") << rep.pairs[p].first << " → " << rep.pairs[p].second << " ("
       << to_string(rep.split.at(rep.families.at(rep.pairs[p].first)));
    for (const auto& i : rep.items)
      if (i.first == rep.pairs[p].first && i.second == rep.pairs[p].second) {
        md << "; " << i.frames[0] << " + " << i.frames[1];
        break;
      }
    md << ")";
  }
  md << ".\n\n";
  const std::vector<std::string> methods = method_names(rep);
  for (Split split : {Split::test, Split::dev}) {
    int n = 0;
    const auto th = truth_hits(rep, split, &n);
    if (n == 0) continue;
    md << "## " << (split == Split::test ? "Test" : "Dev") << " split (" << n << " joined clips)\n\n";
    md << "| method | first | second | both | distance ratio (median, first / second) | jerk (truth) | skate out (own contacts) | "
          "segments won / lost against core (sign-test p) |\n|---|---|---|---|---|---|---|---|\n";
    const std::string& head = judges().front().name;
    const bool has_core = std::find(methods.begin(), methods.end(), "core") != methods.end();
    for (const std::string& m : methods) {
      const Summary s = hetero_summary(rep, m, split);
      if (s.items == 0) continue;
      const auto& h = s.hits.at(head);
      md << "| " << m << " | **" << percent_text(double(h[0]) / s.items) << "** | **" << percent_text(double(h[1]) / s.items)
         << "** | " << percent_text(double(s.both.at(head)) / s.items) << " | " << fixed_text(median_of(s.ratios[0]), 3) << " / "
         << fixed_text(median_of(s.ratios[1]), 3) << " | " << fixed_text(s.jerk / s.items, 1) << " (" << fixed_text(s.jerk_truth / s.items, 1)
         << ") | " << fixed_text(s.skate / s.items, 5) << " | ";
      if (m == "core" || !has_core)
        md << "– |\n";
      else
        md << s.vs_core[0].won << " W / " << s.vs_core[0].lost << " L (p = " << fixed_text(s.vs_core[0].p, 2) << "), "
           << s.vs_core[1].won << " W / " << s.vs_core[1].lost << " L (p = " << fixed_text(s.vs_core[1].p, 2) << ") |\n";
    }
    md << "| *real (the truth's segments)* | " << percent_text(double(th.at(head)[0]) / n) << " | "
       << percent_text(double(th.at(head)[1]) / n) << " | | | | | |\n\n";
    md << "Robustness: recognition per judge, first / second segment.\n\n| method |";
    for (const auto& spec : judges()) md << " " << spec.name << " |";
    md << "\n|---|";
    for (std::size_t k = 0; k < judges().size(); ++k) md << "---|";
    md << "\n";
    for (const std::string& m : methods) {
      const Summary s = hetero_summary(rep, m, split);
      if (s.items == 0) continue;
      md << "| " << m << " |";
      for (const auto& spec : judges()) {
        const auto& h = s.hits.at(spec.name);
        md << " " << percent_text(double(h[0]) / s.items) << " / " << percent_text(double(h[1]) / s.items) << " |";
      }
      md << "\n";
    }
    md << "| *real* |";
    for (const auto& spec : judges())
      md << " " << percent_text(double(th.at(spec.name)[0]) / n) << " / " << percent_text(double(th.at(spec.name)[1]) / n) << " |";
    md << "\n\n";
  }
  return md.str();
}

Status write_heterogeneous_report(const HeterogeneousReport& rep, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return make_error(ErrorCode::io, "cannot create folder: " + ec.message(), dir);
  SF_TRY(write_file_atomic(dir + "/heterogeneous.json", to_json(rep).dump(1) + "\n"));
  return write_file_atomic(dir + "/heterogeneous.md", to_markdown(rep));
}

}  // namespace stylefill::eval
