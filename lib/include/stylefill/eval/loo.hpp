#pragma once
// The held-out evaluation (paper §5.1, made honest): for each fold of a protocol
// (eval/protocol.hpp) hide its clips, synthesize its cells from their actions' neutral
// clips with what remains, exactly as `enhance` does (library::StyleSynthesizer), and
// score the result against the hidden real clips with judges trained without them
// (eval/judge.hpp). The stages, in order:
//   split      which clips a fold hides, which the judge may see (Fold)
//   train      the rotation reference and the judges, from visible clips only
//   synthesize every method on the fold's inputs
//   measure    recognition per judge, distances, foot skate, jerk, deviations
// Recognition features are differences to the same action's neutral clips (a style
// is how a clip departs from neutral). The judges are trained on styled clips only and
// name one of the non-neutral styles: with neutral training clips every one would sit
// at the origin and the identity baseline (the unmodified neutral input, at the origin
// too) would be recognized never, by construction. So identity is measured: it lands
// on one style per action, the chance level (1/14 on Bandai-1).

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/eval/judge.hpp"
#include "stylefill/eval/protocol.hpp"
#include "stylefill/transfer/settings.hpp"

namespace stylefill::eval {

// A method under evaluation: "identity", "core", "windowed", "generalized", "segmented",
// with '+'-separated modifiers, each a setting's eval alias (transfer::setting_table()):
// KEY=VALUE for a number, a choice or a '/'-separated list (win=1/2, or win=paper), and a
// bare flag that turns a boolean setting off (nofoot: foot_cleanup false). method_modifiers()
// lists them.
// "default" is the shipped TransferSettings (what `enhance` runs without a config).
// "copy" is the copy control: each fill is the real clip of the cell's style from the
// nearest source action (skeletal power) that has one, a fill that copies instead of
// transferring. The style judges recognize it; the content judge must not.
struct MethodSpec {
  std::string name;
  bool identity = false;
  bool copy = false;
  transfer::TransferSettings settings;
};
Result<MethodSpec> parse_method_spec(const std::string& spec);
// The modifiers parse_method_spec knows, in table order: "dc=, sall, win=, ...".
std::string method_modifiers();

struct EvalOptions {
  std::vector<std::pair<std::string, std::string>> cells;  // empty: every evaluable cell
  std::vector<MethodSpec> methods;
  std::vector<Protocol> protocols = {Protocol::family};
  std::string families;  // make_families spec; empty: the default rule
  int threads = 0;
  // Restricted databases (Fig. 6/7, Table 1): also evaluate with only the k source
  // actions nearest in skeletal power available, for each k here (0: none).
  std::vector<int> restricted_k;
  // Disjoint judges: the visible actions are split in two halves (judge_half below);
  // each fold is evaluated twice, once with half 0 as the only style sources and a judge
  // trained on half 1 alone, once the other way round. No judge has then seen a clip
  // the style was taken from: recognition stops rewarding a copy of the judge's own
  // training data. Weaker (half the sources, half the judge's training), but unbiased.
  bool disjoint_judges = false;
};

// The half (0 or 1) of an action for EvalOptions::disjoint_judges: actions taken in the
// order of SHA-256("stylefill-judge-v1:" + action) alternate. Names only, never scores.
int judge_half(const std::string& action, const std::vector<std::string>& actions);

// One judge's verdicts on one (cell, method).
struct JudgeScore {
  std::string judge;  // real_hit and identity_hit read each set against its own centre
  int synth_hit = 0, real_hit = 0, identity_hit = 0;
  std::vector<Verdict> synth;  // per synthesized clip
};

// One (protocol, cell, method): counts and metric means over the cell's synthesized
// clips. synth_hit, real_hit, identity_hit and predicted are the headline judge's.
struct CellResult {
  Protocol protocol = Protocol::family;
  Split split = Split::dev;
  std::string fold, family;
  std::string action, style, method;
  int restricted_k = 0;  // 0: the whole corpus
  int half = -1;         // disjoint judges: which half were the sources (-1: not split)
  int synth = 0, synth_hit = 0, real = 0, real_hit = 0, identity = 0, identity_hit = 0;
  std::vector<std::string> predicted;  // per synthesized clip
  std::vector<JudgeScore> judges;      // eval::judges() order
  // The content judge (eval/content_judge.hpp): clips read as their own action, of the
  // synthesized, the hidden real and the unchanged input clips.
  int content_hit = 0, content_real_hit = 0, content_identity_hit = 0;
  double distance_ratio = 0;           // d(synth, real) / d(neutral, real), headline feature space
  double npss = 0, dtw_error = 0, dtw_percent = 0;
  // Skate (heights/s): input, output on the input's contacts (what the cleanup pins),
  // output on its own contacts (what a viewer sees), and the hidden real clips' on theirs.
  double skate_input = 0, skate_output = 0, skate_own = 0, skate_real = 0;
  double jerk_input = 0, jerk_output = 0, jerk_real = 0;
  // Low-foot speed on each clip's own frames (heights/s, metrics.hpp) and the hover of
  // the output's feet over the input's on the input's contacts (heights).
  double low_foot_input = 0, low_foot_output = 0, low_foot_real = 0, hover = 0;
  double root_deviation = 0, bone_deviation = 0;
  int non_finite = 0;
  std::vector<std::string> source_actions;  // where the style came from, nearest first
  std::string synth_digest;                 // SHA-256 of the synthesized clips' channel values
};

// What one fold hid and what its judge and synthesis were built from (for audits and
// the leakage test: digests over the values, not just the ids).
struct FoldInfo {
  Protocol protocol = Protocol::family;
  std::string name;
  int half = -1;
  std::vector<std::string> excluded_actions;
  int hidden_clips = 0, library_clips = 0, judge_clips = 0;
  std::string judge_digest;      // SHA-256 of the judge's training features and labels
  std::vector<double> ridge_weights;  // per judge (eval::judges() order), as cross-validation chose
  std::string reference_digest;  // SHA-256 of the rotation reference
};

struct EvalReport {
  std::string neutral;
  std::vector<std::string> styles, actions;
  Families families;
  std::map<std::string, Split> split;  // per family
  std::vector<FoldInfo> folds;
  std::vector<CellResult> rows;
  nlohmann::json table1;  // skeletal-power action classification (paper Table 1)
  nlohmann::json config;
  double seconds = 0;
};

Result<EvalReport> run_eval(const corpus::Corpus& corpus, const EvalOptions& options);

}  // namespace stylefill::eval
