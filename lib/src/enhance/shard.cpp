#include "stylefill/enhance/shard.hpp"

#include <algorithm>
#include <charconv>
#include <numeric>

#include "stylefill/base/sha256.hpp"
#include "stylefill/corpus/export.hpp"

namespace stylefill::enhance {

Result<ShardSpec> parse_shard_spec(std::string_view text) {
  auto bad = [&] {
    return make_error(ErrorCode::usage, "--shard '" + std::string(text) + "': expected K/N with 1 <= K <= N <= 1000");
  };
  const auto slash = text.find('/');
  if (slash == std::string_view::npos) return bad();
  ShardSpec s;
  auto number = [](std::string_view t, int& out) {
    if (t.empty() || t.size() > 4) return false;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
    return ec == std::errc{} && end == t.data() + t.size();
  };
  if (!number(text.substr(0, slash), s.index) || !number(text.substr(slash + 1), s.count)) return bad();
  if (s.index < 1 || s.count > 1000 || s.index > s.count) return bad();
  return s;
}

std::vector<int> assign_shards(const Plan& plan, int count) {
  std::vector<int> shard(plan.cells.size(), 0);
  std::vector<int> order;
  for (std::size_t i = 0; i < plan.cells.size(); ++i)
    if (plan.cells[i].unfillable.empty() && plan.cells[i].expected_frames > 0) order.push_back(static_cast<int>(i));
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return plan.cells[a].expected_frames > plan.cells[b].expected_frames; });
  std::vector<long long> load(static_cast<std::size_t>(std::max(count, 1)), 0);
  for (int ci : order) {
    const auto k = static_cast<std::size_t>(std::min_element(load.begin(), load.end()) - load.begin());
    load[k] += plan.cells[ci].expected_frames;
    shard[ci] = static_cast<int>(k) + 1;
  }
  return shard;
}

Result<std::string> corpus_state_digest(const corpus::Corpus& corpus) {
  SF_ASSIGN(const std::vector<corpus::ClipRecord> clips, corpus.list_clips());
  SF_ASSIGN(const std::optional<std::string> neutral, corpus.neutral_style());
  std::int64_t max_id = 0;
  for (const auto& c : clips) max_id = std::max(max_id, c.id);
  Sha256 h;
  h.update("stylefill-corpus-state-v1\n");
  h.update(corpus::corpus_digest(clips) + "\n" + std::to_string(max_id) + "\n" + neutral.value_or("") + "\n");
  return h.hex();
}

std::string plan_digest(const std::vector<ShardItem>& items,
                        const std::vector<std::pair<std::string, std::string>>& replaced_cells,
                        std::span<const std::int64_t> removed_clips) {
  Sha256 h;
  h.update("stylefill-shard-plan-v1\n");
  for (const ShardItem& it : items)
    h.update(std::to_string(it.seq) + ' ' + std::to_string(it.shard) + ' ' + it.action + ' ' + it.style + ' ' +
             std::to_string(it.input_id) + ' ' + it.input_hash + '\n');
  h.update("replaced\n");
  for (const auto& [a, s] : replaced_cells) h.update(a + ' ' + s + '\n');
  if (!removed_clips.empty()) {  // refresh; none keeps the digests of plans without
    h.update("removed\n");
    for (const std::int64_t id : removed_clips) h.update(std::to_string(id) + '\n');
  }
  return h.hex();
}

}  // namespace stylefill::enhance
