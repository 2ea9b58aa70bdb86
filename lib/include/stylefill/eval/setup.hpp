#pragma once
// What every evaluation reads before its folds (`eval` and `eval --downstream`): the
// captured clips, their recognition features and the per-action neutral origin, the
// families, the evaluable cells and the dev/test split. Nothing here depends on a fold.

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/library/library.hpp"
#include "stylefill/eval/protocol.hpp"

namespace stylefill::eval {

struct EvalCorpus {
  std::string neutral;  // the corpus's neutral style
  std::string source;   // the corpus path, for messages
  std::vector<library::CapturedClip> captured;         // canonical order (corpus::canonical_less)
  std::vector<Eigen::VectorXd> features;               // clip_features per captured clip
  std::map<std::string, Eigen::VectorXd> neutral_mean;  // per action: mean features of its neutral clips
  std::vector<std::string> styles, actions;            // sorted
  Families families;
  // Cells with real styled clips whose action has neutral clips, sorted.
  std::vector<std::pair<std::string, std::string>> evaluable;
  std::map<std::string, Split> split;  // per family (assign_split)

  // A clip's features as the judges read them: minus its action's neutral mean
  // (a style is how a clip departs from neutral). The action must have neutral clips.
  Eigen::VectorXd delta(const Eigen::VectorXd& features, const std::string& action) const {
    return features - neutral_mean.at(action);
  }
};

// Loads `corpus` for evaluation; `families_spec` as make_families takes it. Features
// are computed on `threads` threads (all when 0). No captured clip is an error.
Result<EvalCorpus> load_eval_corpus(const corpus::Corpus& corpus, const std::string& families_spec, int threads);

}  // namespace stylefill::eval
