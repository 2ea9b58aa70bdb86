#pragma once
// The judges of an evaluation: style classifiers trained on real clips only (they
// stand in for the paper's raters, §5.2). The headline judge is ridge regression on
// every feature; the robustness check repeats the verdict with ridge on posture
// features only, on dynamics features only, and with a second classifier family
// (k-nearest neighbours, k = 5, on every feature). A method change counts as a gain
// only if it holds for all four. Nothing here is tuned on evaluation scores.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "stylefill/eval/classifier.hpp"
#include "stylefill/eval/features.hpp"

namespace stylefill::eval {

enum class JudgeKind { ridge, knn };

struct JudgeSpec {
  std::string name;  // "ridge", "ridge-posture", "ridge-dynamics", "knn"
  JudgeKind kind = JudgeKind::ridge;
  FeatureGroup group = FeatureGroup::all;
};

// The four judges above; the first is the headline.
const std::vector<JudgeSpec>& judges();

// The ridge weights a judge chooses from (relative to the number of training clips).
const std::vector<double>& ridge_grid();

// A judge's reading of one clip. margin = score of the target style − the best other
// score (ridge: regression outputs; k-NN: votes among the k neighbours), > 0 on a hit.
struct Verdict {
  std::string predicted;
  double margin = 0;
};

class Judge {
 public:
  // `x`: feature vectors (clip_features − the action's centre) for `joints` joints;
  // `labels` their styles; `groups` each clip's family, for choosing the ridge weight
  // (empty: the weight 0.1). Standardisation and weight are learned from `x` alone.
  static Judge train(const JudgeSpec& spec, const std::vector<Eigen::VectorXd>& x,
                     const std::vector<std::string>& labels, int joints,
                     const std::vector<std::string>& groups = {});
  Verdict judge(const Eigen::VectorXd& x, const std::string& target) const;
  // A standardized distance in this judge's feature space (for distance ratios), over
  // its time-domain position features only (kPositionBlock): the mean local rotations
  // restate posture in another parameterisation, and their small spreads would
  // dominate a distance while adding nothing a classifier needs them for.
  double distance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const;
  const JudgeSpec& spec() const { return spec_; }
  double ridge_weight() const { return ridge_weight_; }  // the weight chosen (k-NN: 0)

 private:
  Eigen::VectorXd select(const Eigen::VectorXd& x) const;
  JudgeSpec spec_;
  double ridge_weight_ = 0;
  int position_block_ = 0;
  std::vector<int> indices_;
  StyleClassifier ridge_;                 // also the standardisation for k-NN
  std::vector<Eigen::VectorXd> points_;   // k-NN: standardized training points
  std::vector<int> point_class_;          // index into ridge_.classes()
};

}  // namespace stylefill::eval
