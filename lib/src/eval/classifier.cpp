#include "stylefill/eval/classifier.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <vector>

namespace stylefill::eval {

StyleClassifier StyleClassifier::train(const std::vector<Eigen::VectorXd>& x, const std::vector<std::string>& labels,
                                       double ridge) {
  assert(!x.empty() && x.size() == labels.size());
  StyleClassifier c;
  const int n = static_cast<int>(x.size()), d = static_cast<int>(x.front().size());
  c.classes_ = labels;
  std::sort(c.classes_.begin(), c.classes_.end());
  c.classes_.erase(std::unique(c.classes_.begin(), c.classes_.end()), c.classes_.end());
  c.mean_ = Eigen::VectorXd::Zero(d);
  for (const auto& v : x) c.mean_ += v / n;
  Eigen::VectorXd var = Eigen::VectorXd::Zero(d);
  for (const auto& v : x) var += (v - c.mean_).cwiseAbs2() / n;
  // Scale by the spread, floored at 5% of the median spread: a feature that barely
  // varies among real clips must not dominate distances through a tiny divisor.
  std::vector<double> sd;
  for (int k = 0; k < d; ++k)
    if (var[k] > 1e-18) sd.push_back(std::sqrt(var[k]));
  std::sort(sd.begin(), sd.end());
  const double floor = sd.empty() ? 1.0 : 0.05 * sd[sd.size() / 2];
  c.inv_scale_ = Eigen::VectorXd::Zero(d);
  for (int k = 0; k < d; ++k) c.inv_scale_[k] = var[k] > 1e-18 ? 1.0 / std::max(std::sqrt(var[k]), floor) : 0.0;
  Eigen::MatrixXd X(n, d + 1), Y = Eigen::MatrixXd::Constant(n, static_cast<Eigen::Index>(c.classes_.size()), -1.0);
  for (int i = 0; i < n; ++i) {
    X.row(i).head(d) = c.standardize(x[i]).transpose();
    X(i, d) = 1.0;  // bias
    const auto it = std::lower_bound(c.classes_.begin(), c.classes_.end(), labels[i]);
    Y(i, it - c.classes_.begin()) = 1.0;
  }
  Eigen::MatrixXd A = X.transpose() * X;
  A.diagonal().head(d).array() += ridge * n;  // the bias is not penalised
  A(d, d) += 1e-9;
  c.W_ = A.ldlt().solve(X.transpose() * Y);
  return c;
}

Eigen::VectorXd StyleClassifier::standardize(const Eigen::VectorXd& x) const {
  return (x - mean_).cwiseProduct(inv_scale_);
}

Eigen::VectorXd StyleClassifier::scores(const Eigen::VectorXd& x) const {
  Eigen::VectorXd z(x.size() + 1);
  z.head(x.size()) = standardize(x);
  z[x.size()] = 1.0;
  return W_.transpose() * z;
}

std::string StyleClassifier::predict(const Eigen::VectorXd& x) const {
  const Eigen::VectorXd score = scores(x);
  Eigen::Index best = 0;
  for (Eigen::Index k = 1; k < score.size(); ++k)
    if (score[k] > score[best]) best = k;
  return classes_[best];
}

}  // namespace stylefill::eval
