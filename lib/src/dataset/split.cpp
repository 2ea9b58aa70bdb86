#include "split.hpp"

#include <map>
#include <set>

#include "stylefill/eval/protocol.hpp"

namespace stylefill::dataset {

Result<SplitSpec> parse_split(const std::string& text) {
  SplitSpec spec;
  if (text == "family" || text.rfind("family=", 0) == 0) {
    spec.kind = SplitSpec::Kind::family;
    if (text.size() > 7) spec.families = text.substr(7);
    return spec;
  }
  const std::string prefix = "holdout=";
  if (text.rfind(prefix, 0) != 0)
    return make_error(ErrorCode::usage,
                      "--split '" + text + "': expected 'family', 'family=FAMILY=A+B;...' or 'holdout=ACTION:STYLE,...'");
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

// The cells eval can hold out: captured styled cells whose action has neutral clips.
std::vector<std::pair<std::string, std::string>> evaluable_cells(const std::vector<corpus::ClipRecord>& clips,
                                                                 const std::string& neutral) {
  std::set<std::string> with_neutral;
  std::set<std::pair<std::string, std::string>> present;
  for (const auto& c : clips)
    if (c.origin == corpus::Origin::captured) {
      present.insert({c.action, c.style});
      if (c.style == neutral) with_neutral.insert(c.action);
    }
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [a, s] : present)
    if (s != neutral && with_neutral.count(a)) out.push_back({a, s});
  return out;
}

// Family folds and their partition, from the captured clips' labels alone.
Result<std::vector<FoldIndex>> family_folds(const SplitSpec& spec, const std::vector<corpus::ClipRecord>& clips,
                                            const std::string& neutral) {
  std::set<std::string> actions;
  std::set<std::pair<std::string, std::string>> present;
  for (const auto& c : clips)
    if (c.origin == corpus::Origin::captured) {
      actions.insert(c.action);
      present.insert({c.action, c.style});
    }
  const auto evaluable = evaluable_cells(clips, neutral);
  SF_ASSIGN(const eval::Families families,
            eval::make_families(std::vector<std::string>(actions.begin(), actions.end()), spec.families));
  std::map<std::string, int> per_family;
  for (const auto& [a, s] : evaluable) ++per_family[families.at(a)];
  const auto partition = eval::assign_split(per_family);
  std::vector<FoldIndex> out;
  for (const eval::Fold& f : eval::make_folds(eval::Protocol::family, evaluable, families)) {
    FoldIndex fi{f.name, eval::to_string(partition.at(f.name)), f.actions, {}, {}, {}, 0};
    // The fold hides every styled clip of the family, scored cell or not (Fold::hides).
    for (const auto& [a, s] : present)
      if (f.hides(a, s, neutral)) fi.cells.push_back({a, s});
    out.push_back(std::move(fi));
  }
  return out;
}

Result<FoldIndex> holdout_fold(const SplitSpec& spec, const std::vector<corpus::ClipRecord>& clips,
                               const std::string& neutral) {
  FoldIndex fi{"holdout", "holdout", {}, {}, {}, {}, 0};
  const auto evaluable = evaluable_cells(clips, neutral);
  for (const auto& [a, s] : spec.cells) {
    if (std::find(evaluable.begin(), evaluable.end(), std::pair{a, s}) == evaluable.end())
      return make_error(ErrorCode::usage, "--split holdout: cell " + a + ":" + s +
                                              " cannot be held out (it needs real clips, and '" + neutral +
                                              "' clips of its action)");
    if (std::find(fi.cells.begin(), fi.cells.end(), std::pair{a, s}) == fi.cells.end()) fi.cells.push_back({a, s});
    if (std::find(fi.actions.begin(), fi.actions.end(), a) == fi.actions.end()) fi.actions.push_back(a);
  }
  return fi;
}

// Fills a fold's test and train positions.
void assign_clips(FoldIndex& fold, const std::vector<corpus::ClipRecord>& clips, const ClipInputs& inputs) {
  const std::set<std::pair<std::string, std::string>> hidden_cells(fold.cells.begin(), fold.cells.end());
  std::set<std::int64_t> hidden_ids;
  std::set<std::string> hidden_styles;
  for (std::size_t i = 0; i < clips.size(); ++i)
    if (clips[i].origin == corpus::Origin::captured && hidden_cells.count({clips[i].action, clips[i].style})) {
      fold.test.push_back(static_cast<std::int64_t>(i));
      hidden_ids.insert(clips[i].id);
      hidden_styles.insert(clips[i].style);
    }
  for (std::size_t i = 0; i < clips.size(); ++i) {
    if (clips[i].origin == corpus::Origin::captured) {
      if (!hidden_ids.count(clips[i].id)) fold.train.push_back(static_cast<std::int64_t>(i));
      continue;
    }
    bool leaks = !inputs[i] || hidden_styles.count(clips[i].style) > 0;
    if (inputs[i])
      for (const std::int64_t id : *inputs[i]) leaks = leaks || hidden_ids.count(id) > 0;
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
    SF_ASSIGN(FoldIndex f, holdout_fold(spec, clips, neutral));
    folds.push_back(std::move(f));
  }
  for (FoldIndex& f : folds) assign_clips(f, clips, inputs);
  return folds;
}

}  // namespace stylefill::dataset
