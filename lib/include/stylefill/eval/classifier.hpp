#pragma once
// A style classifier for the evaluation: one-vs-rest ridge regression on standardised
// features, solved in closed form (deterministic, no iterations, no seeds). It stands
// in for the paper's human raters (§5.2): trained on real clips only.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace stylefill::eval {

class StyleClassifier {
 public:
  // `x` rows are samples; `labels` their classes. `ridge` is the L2 weight relative to
  // the number of samples. Features with zero spread are ignored.
  static StyleClassifier train(const std::vector<Eigen::VectorXd>& x, const std::vector<std::string>& labels,
                               double ridge = 0.1);
  // The ridge weight of `grid` with the best leave-one-group-out accuracy on (x, labels)
  // (groups: each sample's family, so the weight is chosen the way a judge is used, on
  // actions it never saw); ties go to the larger weight. Features are standardised once
  // on all of x. Fewer than two groups: `fallback`. Solved in the dual, one symmetric
  // eigendecomposition per group serving every weight.
  static double choose_ridge(const std::vector<Eigen::VectorXd>& x, const std::vector<std::string>& labels,
                             const std::vector<std::string>& groups, const std::vector<double>& grid, double fallback);
  std::string predict(const Eigen::VectorXd& x) const;
  // One score per class (classes() order); predict() is the arg max.
  Eigen::VectorXd scores(const Eigen::VectorXd& x) const;
  // The standardisation learned from the training set (for distances in that space).
  Eigen::VectorXd standardize(const Eigen::VectorXd& x) const;
  const std::vector<std::string>& classes() const { return classes_; }

 private:
  // The mean and the floored inverse spreads of `x` (no weights, no classes).
  static StyleClassifier fit_standardisation(const std::vector<Eigen::VectorXd>& x);
  Eigen::VectorXd mean_, inv_scale_;
  Eigen::MatrixXd W_;  // (features + 1) × classes
  std::vector<std::string> classes_;
};

}  // namespace stylefill::eval
