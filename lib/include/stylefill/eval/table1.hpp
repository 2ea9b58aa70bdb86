#pragma once
// Paper Table 1 on a corpus: classify every real clip's action by whole-clip skeletal
// power (Eq. 6), against databases of the neutral clips of a few action subsets
// (columns). Each cell: the action most clips of the row are classified as, and the
// share of the row classified so. A clip is never matched to itself.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "stylefill/transfer/style_db.hpp"

namespace stylefill::eval {

// Columns: all actions, then {walk, run, punch, kick}, {walk, punch}, {punch, kick}
// where the corpus has them (the paper's WRPKJ, RPK, WP, PK).
nlohmann::json table1(const std::vector<transfer::LibraryClip>& library, const std::string& neutral);

}  // namespace stylefill::eval
