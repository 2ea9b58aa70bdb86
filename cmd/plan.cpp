// stylefill plan: what an enhance would fill, from where, and what it cannot fill.
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "stylefill/library/library.hpp"
#include "stylefill/enhance/plan.hpp"
#include "stylefill/transfer/settings_json.hpp"

namespace stylefill::cli {

namespace {

struct PlanOptions {
  std::string db, config, method;
  std::vector<std::string> styles, actions;
  int max_clips_per_cell = 0;
  bool regenerate = false, refresh = false;
  bool json = false;
};

nlohmann::json to_json(const enhance::Plan& plan) {
  nlohmann::json cells = nlohmann::json::array(), unfillable = nlohmann::json::array();
  for (const auto& c : plan.cells) {
    nlohmann::json inputs = nlohmann::json::array(), sources = nlohmann::json::array();
    for (const auto& in : c.inputs)
      inputs.push_back({{"id", in.id}, {"name", in.name}, {"frames", in.frames}, {"already_generated", in.done},
                        {"replaces", in.replaces}});
    for (const auto& s : c.source_actions) sources.push_back({{"action", s.action}, {"power_distance", s.power_distance}});
    nlohmann::json j = {{"action", c.action},        {"style", c.style},
                        {"inputs", inputs},          {"source_actions", sources},
                        {"expected_frames", c.expected_frames}, {"expected_bytes", c.expected_bytes},
                        {"replaces_generated", c.replaces_generated}};
    if (c.unfillable.empty()) {
      cells.push_back(std::move(j));
    } else {
      j["reason"] = c.unfillable;
      unfillable.push_back(std::move(j));
    }
  }
  return {{"neutral", plan.neutral}, {"cells", cells}, {"unfillable", unfillable},
          {"total_frames", plan.total_frames()}, {"stale", stale_json(plan)}};
}

int run_plan(const PlanOptions& o) {
  auto settings = transfer::settings_from_options(o.config, o.method);
  if (!settings.ok()) return report(settings.error());
  transfer::TransferSettings st = *settings;
  auto corpus = corpus::Corpus::open(o.db, corpus::OpenMode::read_only);
  if (!corpus.ok()) return report(corpus.error());
  auto lib = library::load_library(*corpus, st.motion);
  if (!lib.ok()) return report(lib.error());
  enhance::PlanFilter filter{o.styles, o.actions, o.regenerate, o.max_clips_per_cell};
  filter.refresh = o.refresh;
  auto plan = enhance::make_plan(*corpus, *lib, filter, st);
  if (!plan.ok()) return report(plan.error());
  if (o.json) {
    std::cout << to_json(*plan).dump(2) << '\n';
    return kExitOk;
  }
  std::cout << plan->fillable() << " cells to fill (" << plan->total_frames() << " frames), "
            << plan->cells.size() - plan->fillable() << " unfillable; neutral style '" << plan->neutral << "'\n";
  for (const auto& c : plan->cells) {
    std::cout << "  " << std::left << std::setw(28) << (c.action + " x " + c.style);
    if (!c.unfillable.empty()) {
      std::cout << "cannot fill: " << c.unfillable << '\n';
      continue;
    }
    std::cout << c.inputs.size() << " clip(s), " << c.expected_frames << " frames; learn from";
    for (std::size_t k = 0; k < c.source_actions.size() && k < 3; ++k)
      std::cout << ' ' << c.source_actions[k].action << " (" << std::setprecision(3) << c.source_actions[k].power_distance
                << ")";
    if (c.source_actions.size() > 3) std::cout << " +" << c.source_actions.size() - 3 << " more";
    std::cout << '\n';
  }
  print_stale(*plan, std::cout);
  return kExitOk;
}

}  // namespace

void print_stale(const enhance::Plan& plan, std::ostream& out) {
  if (plan.stale.empty()) return;
  out << plan.stale_clips() << " stale generated clip" << (plan.stale_clips() == 1 ? "" : "s") << " in "
      << plan.stale.size() << " cell" << (plan.stale.size() == 1 ? "" : "s")
      << " (made from inputs that have changed since):\n";
  for (const enhance::StaleCell& cell : plan.stale) {
    out << "  " << cell.action << " x " << cell.style << '\n';
    for (const enhance::StaleClip& c : cell.clips) {
      out << "    " << c.name << " (clip " << c.id << "): ";
      for (std::size_t k = 0; k < c.reasons.size(); ++k) out << (k ? ", " : "") << enhance::to_string(c.reasons[k]);
      out << (c.removed ? "; --refresh deletes it" : "") << '\n';
    }
  }
}

nlohmann::json stale_json(const enhance::Plan& plan) {
  nlohmann::json cells = nlohmann::json::array();
  for (const enhance::StaleCell& cell : plan.stale) {
    nlohmann::json clips = nlohmann::json::array();
    for (const enhance::StaleClip& c : cell.clips) {
      clips.push_back({{"id", c.id}, {"name", c.name}, {"take", c.take}, {"content_hash", c.hash},
                       {"reasons", enhance::reasons_json(c.reasons)}, {"removed_by_refresh", c.removed}});
    }
    cells.push_back({{"action", cell.action}, {"style", cell.style}, {"clips", clips}});
  }
  return cells;
}

void setup_plan(CLI::App& app) {
  auto o = std::make_shared<PlanOptions>();
  CLI::App* sub = app.add_subcommand("plan", "List the missing cells an enhance would fill, and how");
  sub->add_option("db", o->db, "Corpus database")->required();
  sub->add_option("--styles", o->styles, "Only these styles (comma-separated)")->delimiter(',');
  sub->add_option("--actions", o->actions, "Only these actions (comma-separated)")->delimiter(',');
  sub->add_option("--method", o->method, "core, windowed, generalized or segmented");
  sub->add_option("--config", o->config, "Transfer settings JSON")->check(CLI::ExistingFile);
  sub->add_option("--max-clips-per-cell", o->max_clips_per_cell, "Stylize at most K neutral clips per cell")->check(CLI::NonNegativeNumber);
  sub->add_flag("--regenerate", o->regenerate, "Also plan cells that hold only generated clips");
  sub->add_flag("--refresh", o->refresh, "Plan as enhance --refresh: the stale clips are made again");
  sub->add_flag("--json", o->json, "Machine-readable plan");
  sub->callback([o] { set_exit_code(run_plan(*o)); });
}

}  // namespace stylefill::cli
