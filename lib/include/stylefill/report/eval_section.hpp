#pragma once
// The evaluation part of the HTML report, read from a `stylefill eval --report DIR`
// folder: the per-method summary, Table 1 and the recognition plot.

#include <nlohmann/json.hpp>
#include <string>

#include "stylefill/base/result.hpp"

namespace stylefill::report {

// {tool, neutral, seconds, method, cells[...], summary[...], table1, recognition_svg
// (base64 data URL, shown as an image so a script inside cannot run)}. `cells` are the
// per-cell verdicts of `method` (the default "core" if evaluated, else the first
// transfer method) for the grid: protocol, split, action, style, synth, synth_hit,
// predicted. DIR/eval.json must exist and have a "summary" array of objects; "rows",
// if present, must be well formed; recognition.svg is optional. Errors name the file.
Result<nlohmann::json> eval_section(const std::string& dir);

}  // namespace stylefill::report
