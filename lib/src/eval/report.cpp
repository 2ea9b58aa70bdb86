#include "stylefill/eval/report.hpp"

#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

#include "stylefill/base/fs.hpp"
#include "stylefill/generated/version.hpp"

namespace stylefill::eval {

namespace {
std::string pct(double v) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << 100.0 * v << "%";
  return s.str();
}
std::string num(double v, int prec = 3) {
  std::ostringstream s;
  s << std::setprecision(prec) << v;
  return s.str();
}
}  // namespace

std::vector<MethodSummary> summarize(const EvalReport& rep, int k) {
  std::vector<MethodSummary> out;
  std::vector<std::string> order;
  for (const auto& r : rep.rows)
    if (r.restricted_k == k && std::find(order.begin(), order.end(), r.method) == order.end()) order.push_back(r.method);
  for (const auto& m : order) {
    MethodSummary s;
    s.method = m;
    int synth = 0, hit = 0, real = 0, real_hit = 0, id = 0, id_hit = 0;
    std::vector<double> ratios;
    for (const auto& r : rep.rows) {
      if (r.method != m || r.restricted_k != k) continue;
      ++s.cells;
      synth += r.synth, hit += r.synth_hit, real += r.real, real_hit += r.real_hit, id += r.identity, id_hit += r.identity_hit;
      ratios.push_back(r.distance_ratio);
      s.npss += r.npss, s.dtw_error += r.dtw_error, s.dtw_percent += r.dtw_percent;
      s.skate_input += r.skate_input, s.skate_output += r.skate_output, s.skate_real += r.skate_real;
      s.jerk_output += r.jerk_output, s.jerk_real += r.jerk_real;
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
    s.jerk_output /= n, s.jerk_real /= n;
    out.push_back(s);
  }
  return out;
}

nlohmann::json to_json(const EvalReport& rep) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : rep.rows)
    rows.push_back({{"action", r.action}, {"style", r.style}, {"method", r.method}, {"restricted_k", r.restricted_k},
                    {"synth", r.synth}, {"synth_hit", r.synth_hit}, {"real", r.real}, {"real_hit", r.real_hit},
                    {"identity", r.identity}, {"identity_hit", r.identity_hit}, {"predicted", r.predicted},
                    {"distance_ratio", r.distance_ratio}, {"npss", r.npss}, {"dtw_error", r.dtw_error},
                    {"dtw_percent_height", r.dtw_percent}, {"skate_input", r.skate_input},
                    {"skate_output", r.skate_output}, {"skate_real", r.skate_real}, {"jerk_input", r.jerk_input},
                    {"jerk_output", r.jerk_output}, {"jerk_real", r.jerk_real}, {"root_deviation", r.root_deviation},
                    {"bone_deviation", r.bone_deviation}, {"non_finite", r.non_finite},
                    {"source_actions", r.source_actions}});
  nlohmann::json summary = nlohmann::json::array();
  std::set<int> ks;
  for (const auto& r : rep.rows) ks.insert(r.restricted_k);
  for (int k : ks)
    for (const auto& s : summarize(rep, k))
      summary.push_back({{"method", s.method}, {"restricted_k", k}, {"cells", s.cells}, {"recognition", s.recognition},
                         {"recognition_real", s.recognition_real}, {"recognition_identity", s.recognition_identity},
                         {"distance_ratio_median", s.distance_ratio_median}, {"npss", s.npss},
                         {"dtw_error", s.dtw_error}, {"dtw_percent_height", s.dtw_percent},
                         {"skate_input", s.skate_input}, {"skate_output", s.skate_output}, {"skate_real", s.skate_real},
                         {"jerk_output", s.jerk_output}, {"jerk_real", s.jerk_real},
                         {"root_deviation_max", s.root_deviation}, {"bone_deviation_max", s.bone_deviation},
                         {"non_finite", s.non_finite}});
  return {{"tool", {{"name", kToolName}, {"version", kVersion}, {"git_commit", kGitCommit}}},
          {"neutral", rep.neutral}, {"styles", rep.styles}, {"actions", rep.actions}, {"config", rep.config},
          {"seconds", rep.seconds}, {"summary", summary}, {"rows", rows}, {"table1", rep.table1}};
}

std::string to_markdown(const EvalReport& rep) {
  std::ostringstream md;
  const auto sum = summarize(rep, 0);
  md << "# stylefill evaluation\n\n"
     << "Leave-one-cell-out on " << (sum.empty() ? 0 : sum.front().cells) << " cells (neutral style `" << rep.neutral
     << "`), tool " << kVersion << " (" << kGitCommit << "), " << num(rep.seconds, 3) << " s.\n\n"
     << "Each cell's real clips are hidden, the cell is synthesized from its action's neutral clips with the rest "
        "of the corpus, and compared with the hidden clips. **Recognition**: a ridge classifier on time-domain "
        "features (root-relative posture and its spread, joint speeds, extents, all / skeleton height), trained on "
        "the real clips without the held-out cell, as differences to the same action's neutral clips; "
        "*real* is its rate on the hidden clips (the ceiling), *identity* on the unmodified neutral input. "
        "**Distance ratio**: d(synthesized, real) / d(neutral, real) in the standardized feature space (< 1: moved "
        "toward the real style). **NPSS**: power-spectrum similarity to the real clip (1 = same). **DTW error**: "
        "root-relative joint position error after DTW alignment. **Skate**: planted-foot speed, skeleton heights/s. "
        "**Jerk**: heights/s³.\n\n";
  md << "## Methods (full database)\n\n"
     << "| method | recognition | real (ceiling) | identity | distance ratio (median) | NPSS | DTW error (cm / % height) | "
        "skate in → out (real) | jerk out (real) | root dev | bone dev | NaN |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& s : sum)
    md << "| " << s.method << " | " << pct(s.recognition) << " | " << pct(s.recognition_real) << " | "
       << pct(s.recognition_identity) << " | " << num(s.distance_ratio_median) << " | " << num(s.npss) << " | "
       << num(s.dtw_error) << " / " << num(s.dtw_percent) << "% | " << num(s.skate_input) << " → "
       << num(s.skate_output) << " (" << num(s.skate_real) << ") | " << num(s.jerk_output) << " (" << num(s.jerk_real)
       << ") | " << num(s.root_deviation) << " | " << num(s.bone_deviation) << " | " << s.non_finite << " |\n";
  std::set<int> ks;
  for (const auto& r : rep.rows) ks.insert(r.restricted_k);
  if (ks.size() > 1) {
    md << "\n## Restricted databases (only the k source actions nearest in skeletal power)\n\n| method |";
    for (int k : ks) md << " " << (k ? "k = " + std::to_string(k) : std::string("all")) << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < ks.size(); ++i) md << "---|";
    md << "\n";
    for (const auto& s0 : sum) {
      md << "| " << s0.method << " |";
      for (int k : ks)
        for (const auto& s : summarize(rep, k))
          if (s.method == s0.method) md << " " << pct(s.recognition) << " (real " << pct(s.recognition_real) << ") |";
      md << "\n";
    }
  }
  // Recognition per style.
  md << "\n## Recognition per style\n\n![recognition per style](recognition.svg)\n\n| style | real |";
  for (const auto& s : sum) md << " " << s.method << " |";
  md << "\n|---|---|";
  for (std::size_t i = 0; i < sum.size(); ++i) md << "---|";
  md << "\n";
  for (const auto& style : rep.styles) {
    if (style == rep.neutral) continue;
    int real = 0, real_hit = 0;
    std::map<std::string, std::pair<int, int>> per;
    for (const auto& r : rep.rows) {
      if (r.style != style || r.restricted_k != 0) continue;
      per[r.method].first += r.synth_hit;
      per[r.method].second += r.synth;
      if (r.method == sum.front().method) real += r.real, real_hit += r.real_hit;
    }
    md << "| " << style << " | " << pct(real ? double(real_hit) / real : 0) << " |";
    for (const auto& s : sum)
      md << " " << pct(per[s.method].second ? double(per[s.method].first) / per[s.method].second : 0) << " |";
    md << "\n";
  }
  // Confusion matrix of the best non-identity method.
  const MethodSummary* best = nullptr;
  for (const auto& s : sum)
    if (s.method != "identity" && (!best || s.recognition > best->recognition)) best = &s;
  if (best) {
    md << "\n## Confusion matrix: " << best->method << " (rows: target style, columns: recognized as)\n\n| |";
    for (const auto& s : rep.styles) md << " " << s << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < rep.styles.size(); ++i) md << "---|";
    md << "\n";
    for (const auto& t : rep.styles) {
      if (t == rep.neutral) continue;
      std::map<std::string, int> c;
      int n = 0;
      for (const auto& r : rep.rows)
        if (r.method == best->method && r.style == t && r.restricted_k == 0)
          for (const auto& p : r.predicted) ++c[p], ++n;
      md << "| **" << t << "** |";
      for (const auto& s : rep.styles) md << " " << (c[s] ? pct(double(c[s]) / n) : std::string("·")) << " |";
      md << "\n";
    }
  }
  // Table 1.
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
  return md.str();
}

std::string recognition_svg(const EvalReport& rep) {
  const auto sum = summarize(rep, 0);
  std::vector<std::string> styles;
  for (const auto& s : rep.styles)
    if (s != rep.neutral) styles.push_back(s);
  std::vector<std::string> series = {"real"};
  for (const auto& s : sum) series.push_back(s.method);
  const char* colors[] = {"#222222", "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"};
  const int group_w = 14 * static_cast<int>(series.size()) + 10, H = 220, left = 40, top = 20;
  const int W = left + group_w * static_cast<int>(styles.size()) + 160;
  std::ostringstream svg;
  svg << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H + 80
      << "' font-family='sans-serif' font-size='10'>\n";
  for (int g = 0; g <= 4; ++g) {
    const int y = top + H - g * H / 4;
    svg << "<line x1='" << left << "' x2='" << W - 160 << "' y1='" << y << "' y2='" << y << "' stroke='#ddd'/>"
        << "<text x='5' y='" << y + 3 << "'>" << g * 25 << "%</text>\n";
  }
  for (std::size_t si = 0; si < styles.size(); ++si) {
    std::map<std::string, std::pair<int, int>> per;
    for (const auto& r : rep.rows) {
      if (r.style != styles[si] || r.restricted_k != 0) continue;
      per[r.method].first += r.synth_hit, per[r.method].second += r.synth;
      if (!sum.empty() && r.method == sum.front().method) per["real"].first += r.real_hit, per["real"].second += r.real;
    }
    const int x0 = left + static_cast<int>(si) * group_w;
    for (std::size_t k = 0; k < series.size(); ++k) {
      const auto [h, n] = per[series[k]];
      const double v = n ? double(h) / n : 0;
      const int bh = static_cast<int>(v * H);
      svg << "<rect x='" << x0 + 14 * k << "' y='" << top + H - bh << "' width='12' height='" << bh << "' fill='"
          << colors[k % 9] << "'/>\n";
    }
    svg << "<text transform='translate(" << x0 + group_w / 2 << "," << top + H + 10 << ") rotate(40)'>" << styles[si]
        << "</text>\n";
  }
  for (std::size_t k = 0; k < series.size(); ++k)
    svg << "<rect x='" << W - 150 << "' y='" << top + 14 * k << "' width='10' height='10' fill='" << colors[k % 9]
        << "'/><text x='" << W - 135 << "' y='" << top + 14 * k + 9 << "'>" << series[k] << "</text>\n";
  svg << "</svg>\n";
  return svg.str();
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
