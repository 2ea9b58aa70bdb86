#pragma once
// The held-out folds of an npz export (private to dataset/): which exported clips each
// fold hides (its test set) and which it leaves to train on.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "stylefill/dataset/npz_export.hpp"

namespace stylefill::dataset {

struct FoldIndex {
  std::string name;       // "holdout", or the family's name
  std::string partition;  // "dev" or "test" (eval's split of families); "holdout"
  std::vector<std::string> actions;                        // actions whose cells are scored
  std::vector<std::pair<std::string, std::string>> cells;  // the hidden (action, style) cells
  std::vector<std::int64_t> test;   // positions (in the export) of the captured clips hidden
  // Every other position but the generated clips that may have read a hidden clip: of
  // a hidden clip's style (their style database held it), derived from or using one, or
  // without provenance.
  std::vector<std::int64_t> train;
  int leaking = 0;  // generated clips left out of train so
};

// What each clip read: for a generated clip, the clip it was derived from and every clip
// in its provenance's `used` list, or nullopt when it has no provenance; empty for
// captured clips.
using ClipInputs = std::vector<std::optional<std::vector<std::int64_t>>>;

// The folds of `spec` over `clips` (the export's order). Family folds follow eval's
// family protocol (a fold hides every captured styled clip of the family's actions;
// families and their dev/test partition by eval/protocol.hpp's rule). A holdout cell must
// be one eval can hold out (captured clips of a styled cell whose action has neutral
// clips); another is a usage error.
Result<std::vector<FoldIndex>> make_fold_indices(const SplitSpec& spec, const std::vector<corpus::ClipRecord>& clips,
                                                 const ClipInputs& inputs, const std::string& neutral);

}  // namespace stylefill::dataset
