#include "stylefill/corpus/coverage.hpp"

#include <algorithm>
#include <set>
#include <tuple>

namespace stylefill::corpus {

const CoverageCell* Coverage::find(const std::string& action, const std::string& style) const {
  const auto it = std::lower_bound(cells.begin(), cells.end(), std::tie(action, style),
                                   [](const CoverageCell& c, const auto& key) {
                                     return std::tie(c.action, c.style) < key;
                                   });
  if (it == cells.end() || it->action != action || it->style != style) return nullptr;
  return &*it;
}

Result<Coverage> coverage(const Corpus& corpus) {
  Coverage cov;
  SF_ASSIGN(const std::optional<std::string> neutral, corpus.neutral_style());
  cov.neutral = neutral.value_or(std::string(kDefaultNeutralStyle));
  SF_ASSIGN(sql::Statement st, corpus.database().prepare(
                                   "SELECT action, style, sum(origin = 'captured'), sum(origin = 'generated') "
                                   "FROM clips GROUP BY action, style"));
  std::set<std::string> actions, styles;
  for (;;) {
    SF_ASSIGN(const bool row, st.step());
    if (!row) break;
    CoverageCell c{st.column_text(0), st.column_text(1), static_cast<int>(st.column_int(2)),
                   static_cast<int>(st.column_int(3))};
    actions.insert(c.action);
    styles.insert(c.style);
    cov.cells.push_back(std::move(c));
  }
  // Sorted here rather than by ORDER BY so the order is std::string's, whatever the collation.
  std::sort(cov.cells.begin(), cov.cells.end(), [](const CoverageCell& a, const CoverageCell& b) {
    return std::tie(a.action, a.style) < std::tie(b.action, b.style);
  });
  cov.actions.assign(actions.begin(), actions.end());
  cov.styles.assign(styles.begin(), styles.end());
  for (const std::string& a : cov.actions)
    for (const std::string& s : cov.styles)
      if (!cov.find(a, s)) cov.missing.push_back({a, s});
  return cov;
}

}  // namespace stylefill::corpus
