#pragma once
// The data of the HTML report (`stylefill report`): the coverage grid with every
// cell's status, and for each shown clip its display positions (report/positions.hpp),
// foot contacts, provenance and the clips it is compared with. It is plain JSON,
// embedded into the page by report/html.hpp and read there by the viewer script.

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "stylefill/corpus/corpus.hpp"

namespace stylefill::report {

struct ReportOptions {
  // Cells whose clips are embedded, with each generated clip's neutral input and
  // style example (parse_cell_list in base/label.hpp). Empty: every clip of the corpus.
  std::vector<std::pair<std::string, std::string>> cells;
  std::string eval_dir;  // a `stylefill eval --report` folder to include; "" for none
  double max_fps = 30;   // display rate: clips above it keep every k-th frame (> 0)
};

// Cell status in the grid, from the clips it holds and the enhancement plan:
// captured (at least one captured clip), generated (generated clips only),
// missing (no clip, but the plan can fill it), unfillable (with the plan's reason;
// a missing neutral cell is unfillable: neutral clips are captured, never synthesized).
inline constexpr const char* kCellStatuses[] = {"captured", "generated", "missing", "unfillable"};

// Builds the report data. Reads the corpus (read-only use), plans with the default
// transfer settings to tell missing from unfillable cells, and loads every embedded
// clip (hash-checked). A cell in options.cells that the corpus does not know is a
// usage error listing the known actions or styles.
//
// Shape: {format, version, tool, corpus{name, neutral, clips, captured, generated},
// actions, styles, cells[{action, style, status, captured, generated, reason, clips}],
// skeletons[{id, names, bone_parents}], clips{id: {name, action, style, take, origin,
// fps, frames, step_frames, skeleton, height, hash, positions{frames, joints, origin,
// step, data}, contacts[{joint, ranges[[first, last]]}], provenance, input, example}},
// eval (see eval_section.hpp) or null}.
Result<nlohmann::json> build_report(const corpus::Corpus& corpus, const ReportOptions& options);

}  // namespace stylefill::report
