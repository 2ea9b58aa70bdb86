#pragma once
// Writing an evaluation: DIR/eval.json (every number, with the config and tool
// version), DIR/index.md (the tables) and DIR/recognition.svg (recognition per style
// and method, drawn directly as SVG).

#include <nlohmann/json.hpp>
#include <string>

#include "stylefill/eval/loo.hpp"

namespace stylefill::eval {

// Per-method summary over the full-database rows (restricted_k = 0).
struct MethodSummary {
  std::string method;
  int cells = 0;
  double recognition = 0, recognition_real = 0, recognition_identity = 0;
  double distance_ratio_median = 0, npss = 0, dtw_error = 0, dtw_percent = 0;
  double skate_input = 0, skate_output = 0, skate_real = 0, jerk_output = 0, jerk_real = 0;
  double root_deviation = 0, bone_deviation = 0;
  int non_finite = 0;
};
std::vector<MethodSummary> summarize(const EvalReport& report, int restricted_k = 0);

nlohmann::json to_json(const EvalReport& report);
std::string to_markdown(const EvalReport& report);
std::string recognition_svg(const EvalReport& report);

// Writes the three files atomically into `dir` (created if missing).
Status write_report(const EvalReport& report, const std::string& dir);

}  // namespace stylefill::eval
