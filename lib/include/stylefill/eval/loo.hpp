#pragma once
// Leave-one-cell-out evaluation (paper §5.1): for each chosen cell (action a, style S)
// that has real clips and whose action has neutral clips, hide the cell's real clips,
// synthesize the cell from a's neutral clips with the rest of the corpus as enhance
// would, and compare with the hidden clips. A style classifier trained on the real
// clips *without* the held-out cell stands in for the paper's raters.
//
// Recognition features are differences to the same action's neutral clips (a style is
// how a clip departs from neutral), so the identity baseline (the neutral input) is the
// zero vector. The rotation reference is the mean of all captured clips, the hidden
// ones included (a mean orientation, not style information; documented leak).

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/transfer/settings.hpp"

namespace stylefill::eval {

// A method under evaluation: "identity", "core", "windowed", "generalized", with
// '+'-separated modifiers: nofoot, dc=signed_mean|magnitude|keep, sall (s over all
// bins), win=SECONDS[/SECONDS...], k=N, pair=dtw|nearest, sel=power|validated,
// phase=paper|style_change.
struct MethodSpec {
  std::string name;
  bool identity = false;
  transfer::TransferSettings settings;
};
Result<MethodSpec> parse_method_spec(const std::string& spec);

struct EvalOptions {
  std::vector<std::pair<std::string, std::string>> cells;  // empty: every evaluable cell
  std::vector<MethodSpec> methods;
  int threads = 0;
  // Restricted databases (Fig. 6/7, Table 1): also evaluate with only the k source
  // actions nearest in skeletal power available, for each k here (0: none).
  std::vector<int> restricted_k;
};

// One (cell, method): counts and metric means over the cell's synthesized clips.
struct CellResult {
  std::string action, style, method;
  int restricted_k = 0;  // 0: the whole corpus
  int synth = 0, synth_hit = 0, real = 0, real_hit = 0, identity = 0, identity_hit = 0;
  std::vector<std::string> predicted;  // per synthesized clip
  double distance_ratio = 0;           // d(synth, real) / d(neutral, real), feature space
  double npss = 0, dtw_error = 0, dtw_percent = 0;
  double skate_input = 0, skate_output = 0, skate_real = 0;
  double jerk_input = 0, jerk_output = 0, jerk_real = 0;
  double root_deviation = 0, bone_deviation = 0;
  int non_finite = 0;
  std::vector<std::string> source_actions;  // where the style came from
};

struct EvalReport {
  std::string neutral;
  std::vector<std::string> styles, actions;
  std::vector<CellResult> rows;
  nlohmann::json table1;  // skeletal-power action classification (paper Table 1)
  nlohmann::json config;
  double seconds = 0;
};

Result<EvalReport> run_eval(const corpus::Corpus& corpus, const EvalOptions& options);

}  // namespace stylefill::eval
