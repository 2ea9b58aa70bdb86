#pragma once
// Writing an evaluation: DIR/eval.json (every number, with the config and tool
// version), DIR/index.md (the tables) and DIR/recognition.svg (recognition per style
// and method, family protocol, test split, drawn directly as SVG).

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "stylefill/eval/loo.hpp"

namespace stylefill::eval {

// Which rows a summary covers. No split: dev and test together.
struct SummaryScope {
  Protocol protocol = Protocol::family;
  std::optional<Split> split;
  int restricted_k = 0;
  std::string judge = "ridge";
};

// Per-method summary over the rows in scope, methods in first-seen order.
struct MethodSummary {
  std::string method;
  int cells = 0;
  double recognition = 0, recognition_real = 0, recognition_identity = 0;
  double distance_ratio_median = 0, npss = 0, dtw_error = 0, dtw_percent = 0;
  double skate_input = 0, skate_output = 0, skate_own = 0, skate_real = 0, jerk_output = 0, jerk_real = 0;
  double root_deviation = 0, bone_deviation = 0;
  int non_finite = 0;
  // The content judge's rates (synthesized, hidden real, unchanged input) and whether the
  // method keeps its action: content ≥ kContentKeep × content_identity.
  double content = 0, content_real = 0, content_identity = 0;
  bool keeps_action = false;
  double jerk_input = 0, low_foot_input = 0, low_foot_output = 0, low_foot_real = 0, hover = 0;
};
std::vector<MethodSummary> summarize(const EvalReport& report, const SummaryScope& scope);

// Cells where method `a` recognizes more (fewer) of its clips than `b`, in scope, and
// the two-sided sign-test p of that count.
struct WinLoss {
  int won = 0, lost = 0;
  double p = 1;
};
WinLoss compare(const EvalReport& report, const SummaryScope& scope, const std::string& a, const std::string& b);

// Two-sided sign test: P(|W − L| at least this large) under p = 1/2 (1 when W = L = 0).
double sign_test_p(int won, int lost);

nlohmann::json to_json(const EvalReport& report);
std::string to_markdown(const EvalReport& report);
std::string recognition_svg(const EvalReport& report);

// Writes the three files atomically into `dir` (created if missing).
Status write_report(const EvalReport& report, const std::string& dir);

}  // namespace stylefill::eval
