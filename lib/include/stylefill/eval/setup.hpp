#pragma once
// What every evaluation reads before its folds (`eval`, `eval --downstream` and
// `eval --heterogeneous`): the captured clips, their recognition features and the
// per-action neutral origin, the families, the evaluable cells and the dev/test split.
// Then the stages every harness runs per fold, shared: hide (a library of the visible
// clips only), train (style judges on centred sets) and synthesize (through
// library::StyleSynthesizer, the path enhance fills with).

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <set>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/library/library.hpp"
#include "stylefill/eval/centre.hpp"
#include "stylefill/eval/judge.hpp"
#include "stylefill/eval/protocol.hpp"
#include "stylefill/transfer/pipeline.hpp"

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

// Hide: the style library of every captured clip whose id is not in `hidden`, with its
// rotation reference from those clips only (library::build_library). `source` names the
// corpus in errors.
Result<std::vector<transfer::LibraryClip>> visible_library(std::span<const library::CapturedClip> captured,
                                                           const motion::MotionSettings& motion, const std::string& neutral,
                                                           const std::set<std::int64_t>& hidden, const std::string& source);
// The library's clips of one skeleton topology (LibraryClip::skeleton), in library order.
std::vector<transfer::LibraryClip> of_skeleton(std::span<const transfer::LibraryClip> library, const std::string& topology);

// Train: the style judges' rows, one set per (action, kind), each centred on its own
// action_centre; kind tells sets of one action apart (downstream: captured 0, fills 1).
// Sets are taken in (action, kind) order; within a set, clips keep the order of add().
class JudgeSets {
 public:
  void add(const std::string& action, int kind, const Eigen::VectorXd& x, const std::string& style);
  bool empty() const { return sets_.empty(); }
  // The centred rows; each row's group is its action's family in `families`.
  CentredRows rows(const Families& families) const;

 private:
  std::map<std::pair<std::string, int>, std::pair<std::vector<Eigen::VectorXd>, std::vector<std::string>>> sets_;
};
// One judge per spec, trained on `rows` (features of skeletons of `joints` joints).
// No rows is an error (a judge trained on nothing would read every clip as one style).
Result<std::vector<Judge>> train_judges(std::span<const JudgeSpec> specs, const CentredRows& rows, int joints);

// Synthesize: every target stylized into `style` from `clips` (one topology) with
// `settings`, on the calling thread, as enhance does; the first failing target's error.
Result<std::vector<transfer::ClipResult>> synthesize(std::vector<transfer::LibraryClip> clips, const std::string& neutral,
                                                     const std::string& style, const transfer::TransferSettings& settings,
                                                     std::span<const motion::Animation> targets);

}  // namespace stylefill::eval
