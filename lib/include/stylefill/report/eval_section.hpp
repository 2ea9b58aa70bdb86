#pragma once
// The evaluation part of the HTML report, read from a `stylefill eval --report DIR`
// folder: the per-method summary, Table 1 and the recognition plot.

#include <nlohmann/json.hpp>
#include <string>

#include "stylefill/base/result.hpp"

namespace stylefill::report {

// {tool, neutral, seconds, cells, summary[...], table1, recognition_svg (base64 data
// URL, shown as an image so a script inside cannot run)}. DIR/eval.json must exist
// and have a "summary" array of objects; recognition.svg is optional. Errors name the file.
Result<nlohmann::json> eval_section(const std::string& dir);

}  // namespace stylefill::report
