// stylefill coverage DB [--json] : which (action, style) cells have clips.
#include <algorithm>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "stylefill/corpus/coverage.hpp"

namespace stylefill::cli {

namespace {

struct CoverageOptions {
  std::string db;
  bool json = false;
};

constexpr std::string_view kMissingMark = "--";

void print_json(const corpus::Coverage& cov) {
  nlohmann::ordered_json j;
  j["neutral"] = cov.neutral;
  j["actions"] = cov.actions;
  j["styles"] = cov.styles;
  j["cells"] = nlohmann::ordered_json::array();
  for (const auto& c : cov.cells)
    j["cells"].push_back({{"action", c.action}, {"style", c.style}, {"captured", c.captured}, {"generated", c.generated}});
  j["missing"] = nlohmann::ordered_json::array();
  for (const auto& m : cov.missing) j["missing"].push_back({{"action", m.action}, {"style", m.style}});
  std::cout << j.dump(2) << '\n';
}

// Actions as rows, styles as columns, "captured+generated" per cell, kMissingMark
// where there is no clip; the neutral style's column is marked with '*'.
void print_table(const corpus::Coverage& cov) {
  if (cov.actions.empty()) {
    std::cout << "the corpus has no clips (neutral style: " << cov.neutral << ")\n";
    return;
  }
  const std::string corner = "action \\ style";
  std::size_t row_w = corner.size();
  for (const auto& a : cov.actions) row_w = std::max(row_w, a.size());
  std::vector<std::string> heads;
  for (const auto& s : cov.styles) heads.push_back(s == cov.neutral ? s + "*" : s);
  auto cell_text = [&](const std::string& a, const std::string& s) {
    const corpus::CoverageCell* c = cov.find(a, s);
    return c ? std::to_string(c->captured) + "+" + std::to_string(c->generated) : std::string(kMissingMark);
  };
  std::vector<std::size_t> width(cov.styles.size());
  for (std::size_t k = 0; k < cov.styles.size(); ++k) {
    width[k] = heads[k].size();
    for (const auto& a : cov.actions) width[k] = std::max(width[k], cell_text(a, cov.styles[k]).size());
  }
  auto pad = [](const std::string& s, std::size_t w) { return s + std::string(w > s.size() ? w - s.size() : 0, ' '); };
  auto print_row = [&](const std::string& first, auto&& text_of) {
    std::string line = pad(first, row_w);
    for (std::size_t k = 0; k < cov.styles.size(); ++k) line += "  " + pad(text_of(k), width[k]);
    line.erase(line.find_last_not_of(' ') + 1);
    std::cout << line << '\n';
  };
  print_row(corner, [&](std::size_t k) { return heads[k]; });
  for (const auto& a : cov.actions) print_row(a, [&](std::size_t k) { return cell_text(a, cov.styles[k]); });
  std::cout << '\n'
            << cov.actions.size() << " actions x " << cov.styles.size() << " styles: " << cov.cells.size()
            << " cells with clips, " << cov.missing.size() << " missing (" << kMissingMark << ").\n"
            << "Counts are captured+generated; * marks the neutral style '" << cov.neutral << "'.\n";
}

int run_coverage(const CoverageOptions& o) {
  auto db = corpus::Corpus::open(o.db, corpus::OpenMode::read_only);
  if (!db.ok()) return report(db.error());
  auto cov = corpus::coverage(*db);
  if (!cov.ok()) return report(cov.error());
  if (o.json)
    print_json(*cov);
  else
    print_table(*cov);
  return kExitOk;
}

}  // namespace

void setup_coverage(CLI::App& app) {
  auto opts = std::make_shared<CoverageOptions>();
  CLI::App* sub = app.add_subcommand("coverage", "Show which (action, style) cells have clips and which are missing");
  sub->add_option("DB", opts->db, "Corpus file (must exist)")->required();
  sub->add_flag("--json", opts->json,
                "Print {\"neutral\", \"actions\", \"styles\", \"cells\": [{action, style, captured, generated}], "
                "\"missing\": [{action, style}]}");
  sub->callback([opts] { set_exit_code(run_coverage(*opts)); });
}

}  // namespace stylefill::cli
