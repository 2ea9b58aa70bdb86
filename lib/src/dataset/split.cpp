#include "split.hpp"

#include <map>
#include <set>

#include "stylefill/eval/protocol.hpp"

namespace stylefill::dataset {

Result<SplitSpec> parse_split(const std::string& text) {
  SplitSpec spec;
  if (text == "family") {
    spec.kind = SplitSpec::Kind::family;
    return spec;
  }
  const std::string prefix = "holdout=";
  if (text.rfind(prefix, 0) != 0)
    return make_error(ErrorCode::usage, "--split '" + text + "': expected 'family' or 'holdout=ACTION:STYLE,...'");
  spec.kind = SplitSpec::Kind::holdout;
  std::size_t at = prefix.size();
  while (at <= text.size()) {
    const std::size_t comma = std::min(text.find(',', at), text.size());
    const std::string cell = text.substr(at, comma - at);
    const std::size_t colon = cell.find(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == cell.size())
      return make_error(ErrorCode::usage, "--split holdout: '" + cell + "' is not ACTION:STYLE");
    spec.cells.emplace_back(cell.substr(0, colon), cell.substr(colon + 1));
    at = comma + 1;
  }
  return spec;
}

namespace {

// Family folds and their partition, from the captured clips' labels alone.
Result<std::vector<FoldIndex>> family_folds(const SplitSpec& spec, const std::vector<corpus::ClipRecord>& clips,
                                            const std::string& neutral) {
  std::set<std::string> actions, with_neutral;
  std::set<std::pair<std::string, std::string>> present;
  for (const auto& c : clips) {
    if (c.origin != corpus::Origin::captured) continue;
    actions.insert(c.action);
    present.insert({c.action, c.style});
    if (c.style == neutral) with_neutral.insert(c.action);
  }
  std::vector<std::pair<std::string, std::string>> evaluable;
  for (const auto& [a, s] : present)
    if (s != neutral && with_neutral.count(a)) evaluable.push_back({a, s});
  SF_ASSIGN(const eval::Families families,
            eval::make_families(std::vector<std::string>(actions.begin(), actions.end()), spec.families));
  std::map<std::string, int> per_family;
  for (const auto& [a, s] : evaluable) ++per_family[families.at(a)];
  const auto partition = eval::assign_split(per_family);
  std::vector<FoldIndex> out;
  for (const eval::Fold& f : eval::make_folds(eval::Protocol::family, evaluable, families)) {
    FoldIndex fi{f.name, eval::to_string(partition.at(f.name)), f.actions, f.cells, {}, {}, 0};
    // The fold hides every styled clip of the family, scored cell or not (Fold::hides).
    fi.cells.clear();
    for (const auto& [a, s] : present)
      if (f.hides(a, s, neutral)) fi.cells.push_back({a, s});
    out.push_back(std::move(fi));
  }
  return out;
}

Result<FoldIndex> holdout_fold(const SplitSpec& spec, const std::vector<corpus::ClipRecord>& clips) {
  FoldIndex fi{"holdout", "holdout", {}, {}, {}, {}, 0};
  for (const auto& [a, s] : spec.cells) {
    bool found = false;
    for (const auto& c : clips) found = found || (c.origin == corpus::Origin::captured && c.action == a && c.style == s);
    if (!found)
      return make_error(ErrorCode::usage, "--split holdout: the cell " + a + ":" + s + " has no captured clip");
    if (std::find(fi.cells.begin(), fi.cells.end(), std::pair{a, s}) == fi.cells.end()) fi.cells.push_back({a, s});
    if (std::find(fi.actions.begin(), fi.actions.end(), a) == fi.actions.end()) fi.actions.push_back(a);
  }
  return fi;
}

// Fills a fold's test and train positions.
void assign_clips(FoldIndex& fold, const std::vector<corpus::ClipRecord>& clips, const ClipInputs& inputs) {
  const std::set<std::pair<std::string, std::string>> hidden_cells(fold.cells.begin(), fold.cells.end());
  std::set<std::int64_t> hidden_ids;
  for (std::size_t i = 0; i < clips.size(); ++i)
    if (clips[i].origin == corpus::Origin::captured && hidden_cells.count({clips[i].action, clips[i].style})) {
      fold.test.push_back(static_cast<std::int64_t>(i));
      hidden_ids.insert(clips[i].id);
    }
  for (std::size_t i = 0; i < clips.size(); ++i) {
    if (clips[i].origin == corpus::Origin::captured) {
      if (!hidden_ids.count(clips[i].id)) fold.train.push_back(static_cast<std::int64_t>(i));
      continue;
    }
    bool leaks = false;
    for (const std::int64_t id : inputs[i]) leaks = leaks || hidden_ids.count(id) > 0;
    if (leaks)
      ++fold.leaking;
    else
      fold.train.push_back(static_cast<std::int64_t>(i));
  }
}

}  // namespace

Result<std::vector<FoldIndex>> make_fold_indices(const SplitSpec& spec, const std::vector<corpus::ClipRecord>& clips,
                                                 const ClipInputs& inputs, const std::string& neutral) {
  std::vector<FoldIndex> folds;
  if (spec.kind == SplitSpec::Kind::family) {
    SF_ASSIGN(folds, family_folds(spec, clips, neutral));
  } else if (spec.kind == SplitSpec::Kind::holdout) {
    SF_ASSIGN(FoldIndex f, holdout_fold(spec, clips));
    folds.push_back(std::move(f));
  }
  for (FoldIndex& f : folds) assign_clips(f, clips, inputs);
  return folds;
}

}  // namespace stylefill::dataset
