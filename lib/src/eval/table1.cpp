#include "stylefill/eval/table1.hpp"

#include <algorithm>
#include <map>
#include <set>

#include "stylefill/transfer/core.hpp"

namespace stylefill::eval {

nlohmann::json table1(const std::vector<transfer::LibraryClip>& library, const std::string& neutral) {
  if (library.empty()) return nlohmann::json::object();
  const auto& layout = library.front().motion->dofs;
  spectral::FftPlans plans;
  for (const auto& c : library) plans.prepare(c.motion->frame_count);
  spectral::FftScratch scratch(plans.max_length());
  std::vector<Eigen::VectorXd> power;
  for (const auto& c : library)
    power.push_back(transfer::clip_power(transfer::clip_spectrum(*c.motion, layout, plans, scratch), {}));
  std::set<std::string> actions;
  for (const auto& c : library) actions.insert(c.action);
  std::vector<std::pair<std::string, std::vector<std::string>>> columns = {{"all", {actions.begin(), actions.end()}}};
  for (const auto& subset : std::vector<std::vector<std::string>>{{"walk", "run", "punch", "kick"}, {"walk", "punch"}, {"punch", "kick"}}) {
    bool ok = true;
    for (const auto& a : subset) ok &= actions.count(a) > 0;
    if (!ok) continue;
    std::string name;
    for (const auto& a : subset) name += (name.empty() ? "" : ",") + a;
    columns.push_back({name, subset});
  }
  nlohmann::json out = {{"columns", nlohmann::json::array()}, {"rows", nlohmann::json::array()}};
  for (const auto& [name, subset] : columns) out["columns"].push_back(name);
  for (const std::string& row : actions) {
    nlohmann::json cells = nlohmann::json::array();
    for (const auto& [name, subset] : columns) {
      std::map<std::string, int> votes;
      int n = 0;
      for (std::size_t q = 0; q < library.size(); ++q) {
        if (library[q].action != row) continue;
        double best = std::numeric_limits<double>::infinity();
        std::string best_action;
        for (std::size_t d = 0; d < library.size(); ++d) {
          if (d == q || library[d].style != neutral) continue;
          if (std::find(subset.begin(), subset.end(), library[d].action) == subset.end()) continue;
          if (power[d].size() != power[q].size()) continue;
          const double dist = (power[d] - power[q]).squaredNorm();
          if (dist < best) {
            best = dist;
            best_action = library[d].action;
          }
        }
        if (best_action.empty()) continue;
        ++votes[best_action];
        ++n;
      }
      std::string top;
      int top_n = 0;
      for (const auto& [a, v] : votes)
        if (v > top_n) top = a, top_n = v;
      cells.push_back({{"column", name}, {"top", top}, {"share", n ? double(top_n) / n : 0.0}, {"clips", n}});
    }
    out["rows"].push_back({{"action", row}, {"cells", cells}});
  }
  return out;
}

}  // namespace stylefill::eval
