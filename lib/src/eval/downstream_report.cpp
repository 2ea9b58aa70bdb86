#include <filesystem>
#include <iomanip>
#include <map>
#include <sstream>

#include "stylefill/base/fs.hpp"
#include "stylefill/eval/bar_chart.hpp"
#include "stylefill/eval/downstream.hpp"
#include "stylefill/eval/report.hpp"
#include "stylefill/generated/version.hpp"

namespace stylefill::eval {

namespace {

std::string fixed(double v, int prec) { return fixed_text(v, prec); }

// Sums over a set of cells (one fold, or all of a split).
struct Totals {
  int cells = 0, real = 0;
  std::map<std::string, std::array<int, 3>> hits;
  std::array<int, 3> pairs{}, transfer_hits{};
  std::array<double, 3> percent{}, error{};  // sums over pairs
  int copy_back = 0;
  // enhanced against limited, per cell: classifier (per judge) and transfer error.
  std::map<std::string, WinLoss> classifier_wl;
  WinLoss transfer_wl;
};

void add(Totals& t, const DownstreamCell& c) {
  ++t.cells;
  t.real += c.real;
  for (const auto& [j, h] : c.classifier_hits) {
    for (int v = 0; v < 3; ++v) t.hits[j][v] += h[v];
    auto& wl = t.classifier_wl[j];
    wl.won += h[1] > h[0];
    wl.lost += h[1] < h[0];
  }
  for (int v = 0; v < 3; ++v) {
    t.pairs[v] += c.transfer_pairs[v];
    t.transfer_hits[v] += c.transfer_hits[v];
    t.percent[v] += c.transfer_percent[v] * c.transfer_pairs[v];
    t.error[v] += c.transfer_error[v] * c.transfer_pairs[v];
  }
  // Copy-back cells are equal by construction: no verdict.
  if (c.transfer_pairs[0] > 0 && c.transfer_pairs[1] > 0 && !c.copy_back) {
    t.transfer_wl.won += c.transfer_percent[1] < c.transfer_percent[0];
    t.transfer_wl.lost += c.transfer_percent[1] > c.transfer_percent[0];
  }
  t.copy_back += c.copy_back;
}

void finish(Totals& t) {
  for (auto& [j, wl] : t.classifier_wl) wl.p = sign_test_p(wl.won, wl.lost);
  t.transfer_wl.p = sign_test_p(t.transfer_wl.won, t.transfer_wl.lost);
}

// Per split: fold name -> totals, in fold order, plus the split's total.
struct SplitTable {
  std::vector<std::string> folds;
  std::map<std::string, Totals> per_fold;
  Totals all;
};

SplitTable table_of(const DownstreamReport& rep, Split split) {
  SplitTable t;
  for (const auto& c : rep.cells) {
    if (c.split != split) continue;
    if (!t.per_fold.count(c.fold)) t.folds.push_back(c.fold);
    add(t.per_fold[c.fold], c);
    add(t.all, c);
  }
  for (auto& [f, tot] : t.per_fold) finish(tot);
  finish(t.all);
  return t;
}

std::string rate(int hits, int n) { return n ? percent_text(double(hits) / n) : "n/a"; }

nlohmann::json totals_json(const Totals& t) {
  nlohmann::json j = {{"cells", t.cells}, {"real_clips", t.real}, {"copy_back_cells", t.copy_back}};
  for (const auto& [judge, h] : t.hits) {
    nlohmann::json per;
    for (int v = 0; v < 3; ++v) per[kVersionNames[v]] = t.real ? double(h[v]) / t.real : 0.0;
    const WinLoss& wl = t.classifier_wl.at(judge);
    per["enhanced_vs_limited"] = {{"won", wl.won}, {"lost", wl.lost}, {"p", wl.p}};
    j["classifier"][judge] = per;
  }
  for (int v = 0; v < 3; ++v)
    j["transfer"][kVersionNames[v]] = {
        {"pairs", t.pairs[v]},
        {"dtw_error", t.pairs[v] ? nlohmann::json(t.error[v] / t.pairs[v]) : nlohmann::json()},
        {"dtw_percent_height", t.pairs[v] ? nlohmann::json(t.percent[v] / t.pairs[v]) : nlohmann::json()},
        {"recognition", t.pairs[v] ? nlohmann::json(double(t.transfer_hits[v]) / t.pairs[v]) : nlohmann::json()}};
  j["transfer"]["enhanced_vs_limited"] = {{"won", t.transfer_wl.won}, {"lost", t.transfer_wl.lost}, {"p", t.transfer_wl.p}};
  return j;
}

}  // namespace

nlohmann::json to_json(const DownstreamReport& rep) {
  nlohmann::json j;
  j["tool"] = {{"name", kToolName}, {"version", kVersion}, {"commit", kGitCommit}};
  j["config"] = rep.config;
  j["seconds"] = rep.seconds;
  j["neutral"] = rep.neutral;
  for (Split s : {Split::test, Split::dev}) {
    const SplitTable t = table_of(rep, s);
    nlohmann::json per;
    for (const auto& f : t.folds) per[f] = totals_json(t.per_fold.at(f));
    j["summary"][to_string(s)] = {{"all", totals_json(t.all)}, {"folds", per}};
  }
  j["folds"] = nlohmann::json::array();
  for (const auto& f : rep.folds) {
    nlohmann::json full = nlohmann::json::object();
    for (const auto& [id, ts] : f.full) full[std::to_string(id)] = ts.captured_ids.size();
    j["folds"].push_back({{"name", f.name},
                          {"excluded_actions", f.excluded_actions},
                          {"library_ids", f.library_ids},
                          {"limited_training_ids", f.limited.captured_ids},
                          {"enhanced_training_ids", f.enhanced.captured_ids},
                          {"enhanced_filled_clips", f.enhanced.filled},
                          {"full_training_size_per_scored_clip", full}});
  }
  j["cells"] = nlohmann::json::array();
  for (const auto& c : rep.cells) {
    nlohmann::json e = {{"fold", c.fold},   {"family", c.family}, {"split", to_string(c.split)},
                        {"action", c.action}, {"style", c.style},  {"real", c.real},
                        {"copy_back", c.copy_back}};
    for (const auto& [judge, h] : c.classifier_hits) e["classifier_hits"][judge] = h;
    for (int v = 0; v < 3; ++v)
      e["transfer"][kVersionNames[v]] = {{"pairs", c.transfer_pairs[v]},
                                         {"hits", c.transfer_hits[v]},
                                         {"dtw_error", c.transfer_pairs[v] ? nlohmann::json(c.transfer_error[v]) : nlohmann::json()},
                                         {"dtw_percent_height",
                                          c.transfer_pairs[v] ? nlohmann::json(c.transfer_percent[v]) : nlohmann::json()}};
    j["cells"].push_back(std::move(e));
  }
  return j;
}

std::string to_markdown(const DownstreamReport& rep) {
  std::ostringstream md;
  md << "# Downstream evaluation (paper Fig. 7): does the fill help?\n\n"
     << "`stylefill eval --downstream --protocol " << to_string(rep.protocol) << "`, " << kToolName << " " << kVersion
     << " (commit " << kGitCommit << "), " << fixed(rep.seconds, 0) << " s. Each fold hides every styled clip of its "
     << "actions. **limited**: the corpus without them (what a user has); **enhanced**: limited plus the fold's cells "
     << "filled with the default settings from limited alone; **full**: the real corpus, the ceiling (a scored clip "
     << "never trains on itself). Scored on the fold's real styled clips. W/L: cells where enhanced does better / "
     << "worse than limited (transfer: lower DTW error, copy-back cells left out); p: two-sided sign test.\n\n";
  const auto judges = rep.cells.empty() ? std::vector<std::string>{} : [&] {
    std::vector<std::string> out;
    for (const auto& [j, h] : rep.cells.front().classifier_hits) out.push_back(j);
    return out;
  }();
  for (Split s : {Split::test, Split::dev}) {
    const SplitTable t = table_of(rep, s);
    if (t.all.cells == 0) continue;
    md << "## " << to_string(s) << " split\n\n### Downstream style classifier: real clips recognized\n\n| fold | cells | real clips |";
    for (const auto& j : judges) md << " " << j << " limited | " << j << " enhanced | " << j << " full | " << j << " W/L (p) |";
    md << "\n|---|---|---|";
    for (std::size_t k = 0; k < judges.size(); ++k) md << "---|---|---|---|";
    md << "\n";
    auto row = [&](const std::string& name, const Totals& x) {
      md << "| " << name << " | " << x.cells << " | " << x.real << " |";
      for (const auto& j : judges) {
        const auto& h = x.hits.at(j);
        const WinLoss& wl = x.classifier_wl.at(j);
        md << " " << rate(h[0], x.real) << " | " << rate(h[1], x.real) << " | " << rate(h[2], x.real) << " | " << wl.won
           << "/" << wl.lost << " (" << fixed(wl.p, 3) << ") |";
      }
      md << "\n";
    };
    for (const auto& f : t.folds) row(f, t.per_fold.at(f));
    row("**all**", t.all);
    md << "\n### Same-action transfer (Eq. 5, a styled clip of the action as the source)\n\n"
       << "| fold | DTW joint error, % height: limited | enhanced | full | recognized: limited | enhanced | full | "
          "pairs limited / enhanced / full | W/L (p) | copy-back cells |\n|---|---|---|---|---|---|---|---|---|---|\n";
    auto trow = [&](const std::string& name, const Totals& x) {
      md << "| " << name << " |";
      for (int v = 0; v < 3; ++v) md << " " << (x.pairs[v] ? fixed(x.percent[v] / x.pairs[v], 2) : "n/a") << " |";
      for (int v = 0; v < 3; ++v) md << " " << rate(x.transfer_hits[v], x.pairs[v]) << " |";
      md << " " << x.pairs[0] << " / " << x.pairs[1] << " / " << x.pairs[2] << " | " << x.transfer_wl.won << "/"
         << x.transfer_wl.lost << " (" << fixed(x.transfer_wl.p, 3) << ") | " << x.copy_back << " |\n";
    };
    for (const auto& f : t.folds) trow(f, t.per_fold.at(f));
    trow("**all**", t.all);
    md << "\n";
  }
  md << "![downstream classifier, test split](downstream.svg)\n\n"
     << "Copy-back cells: the action has one neutral take, so the enhanced source was filled from the input itself "
     << "and the same-action transfer gives the fill back (Eq. 5 with the input as its own reference): enhanced "
     << "equals limited there by construction, not by measurement. full is n/a where the cell has one real take.\n";
  return md.str();
}

Status write_downstream_report(const DownstreamReport& rep, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return make_error(ErrorCode::io, "cannot create folder: " + ec.message(), dir);
  const SplitTable t = table_of(rep, Split::test);
  BarChart chart;
  chart.title = to_string(rep.protocol) + " protocol, test split, ridge";
  chart.series = {"limited", "enhanced", "full"};
  for (const auto& f : t.folds) {
    const Totals& x = t.per_fold.at(f);
    chart.groups.push_back(f);
    std::vector<double> v;
    for (int k = 0; k < 3; ++k) v.push_back(x.real && x.hits.count("ridge") ? double(x.hits.at("ridge")[k]) / x.real : 0.0);
    chart.values.push_back(std::move(v));
  }
  SF_TRY(write_file_atomic(dir + "/downstream.json", to_json(rep).dump(1) + "\n"));
  SF_TRY(write_file_atomic(dir + "/downstream.svg", bar_chart_svg(chart)));
  return write_file_atomic(dir + "/downstream.md", to_markdown(rep));
}

}  // namespace stylefill::eval
