#include "schedule.hpp"

#include <map>

namespace stylefill::enhance {

WorkSchedule schedule_work(const Plan& plan, const std::vector<transfer::LibraryClip>& library,
                           const std::vector<int>& shard_of) {
  std::map<std::int64_t, const transfer::LibraryClip*> by_id;
  for (const auto& c : library) by_id[c.id] = &c;
  WorkSchedule s;
  std::map<std::pair<std::string, std::string>, std::size_t> group_of;
  for (std::size_t ci = 0; ci < plan.cells.size(); ++ci) {
    const PlanCell& c = plan.cells[ci];
    if (!c.unfillable.empty()) continue;
    for (std::size_t ii = 0; ii < c.inputs.size(); ++ii) {
      if (c.inputs[ii].done) continue;
      const transfer::LibraryClip* t = by_id.at(c.inputs[ii].id);
      const auto key = std::make_pair(c.style, t->skeleton);
      auto [it, fresh] = group_of.emplace(key, s.groups.size());
      if (fresh) s.groups.push_back({c.style, t->skeleton, {}});
      s.groups[it->second].items.push_back({static_cast<int>(ci), static_cast<int>(ii), t});
    }
  }
  for (WorkGroup& g : s.groups)
    for (WorkItem& it : g.items) {
      it.seq = static_cast<int>(s.all_items.size());
      const PlanCell& c = plan.cells[it.cell];
      s.all_items.push_back({it.seq, shard_of.empty() ? 0 : shard_of[it.cell], c.action, c.style,
                             c.inputs[it.input].id, c.inputs[it.input].hash});
    }
  return s;
}

void keep_shard(WorkSchedule& s, const std::vector<int>& shard_of, int index) {
  for (WorkGroup& g : s.groups) std::erase_if(g.items, [&](const WorkItem& it) { return shard_of[it.cell] != index; });
  std::erase_if(s.groups, [](const WorkGroup& g) { return g.items.empty(); });
}

}  // namespace stylefill::enhance
