#include "stylefill/eval/classifier.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <set>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <vector>

namespace stylefill::eval {

StyleClassifier StyleClassifier::fit_standardisation(const std::vector<Eigen::VectorXd>& x) {
  StyleClassifier c;
  const int n = static_cast<int>(x.size()), d = static_cast<int>(x.front().size());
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
  return c;
}

StyleClassifier StyleClassifier::train(const std::vector<Eigen::VectorXd>& x, const std::vector<std::string>& labels,
                                       double ridge) {
  assert(!x.empty() && x.size() == labels.size());
  StyleClassifier c = fit_standardisation(x);
  const int n = static_cast<int>(x.size()), d = static_cast<int>(x.front().size());
  c.classes_ = labels;
  std::sort(c.classes_.begin(), c.classes_.end());
  c.classes_.erase(std::unique(c.classes_.begin(), c.classes_.end()), c.classes_.end());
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

double StyleClassifier::choose_ridge(const std::vector<Eigen::VectorXd>& x, const std::vector<std::string>& labels,
                                     const std::vector<std::string>& groups, const std::vector<double>& grid,
                                     double fallback) {
  assert(x.size() == labels.size() && x.size() == groups.size() && !grid.empty());
  const std::set<std::string> names(groups.begin(), groups.end());
  if (names.size() < 2) return fallback;
  const StyleClassifier whole = fit_standardisation(x);
  std::vector<std::string> classes = labels;
  std::sort(classes.begin(), classes.end());
  classes.erase(std::unique(classes.begin(), classes.end()), classes.end());
  const int n = static_cast<int>(x.size()), d = static_cast<int>(x.front().size());
  Eigen::MatrixXd Z(n, d);
  for (int i = 0; i < n; ++i) Z.row(i) = whole.standardize(x[i]).transpose();
  std::vector<int> label(n);
  for (int i = 0; i < n; ++i)
    label[i] = static_cast<int>(std::lower_bound(classes.begin(), classes.end(), labels[i]) - classes.begin());
  std::vector<int> hits(grid.size(), 0);
  for (const std::string& g : names) {
    std::vector<int> tr, te;
    for (int i = 0; i < n; ++i) (groups[i] == g ? te : tr).push_back(i);
    const int m = static_cast<int>(tr.size());
    Eigen::MatrixXd Xt(m, d), Yt = Eigen::MatrixXd::Constant(m, static_cast<Eigen::Index>(classes.size()), -1.0);
    for (int r = 0; r < m; ++r) {
      Xt.row(r) = Z.row(tr[r]);
      Yt(r, label[tr[r]]) = 1.0;
    }
    // Centring makes the unpenalised bias exact: ridge on centred data, then the means.
    const Eigen::RowVectorXd xm = Xt.colwise().mean(), ym = Yt.colwise().mean();
    Xt.rowwise() -= xm;
    Yt.rowwise() -= ym;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Xt * Xt.transpose());
    Eigen::MatrixXd Xq(te.size(), d);
    for (std::size_t r = 0; r < te.size(); ++r) Xq.row(static_cast<Eigen::Index>(r)) = Z.row(te[r]) - xm;
    const Eigen::MatrixXd P = Xq * Xt.transpose() * eig.eigenvectors(), Q = eig.eigenvectors().transpose() * Yt;
    for (std::size_t k = 0; k < grid.size(); ++k) {
      const Eigen::VectorXd inv = (eig.eigenvalues().array().max(0.0) + grid[k] * m).inverse();
      const Eigen::MatrixXd S = (P * inv.asDiagonal() * Q).rowwise() + ym;
      for (std::size_t r = 0; r < te.size(); ++r) {
        Eigen::Index best = 0;
        S.row(static_cast<Eigen::Index>(r)).maxCoeff(&best);
        hits[k] += best == label[te[r]];
      }
    }
  }
  std::size_t best = 0;
  for (std::size_t k = 1; k < grid.size(); ++k)
    if (hits[k] > hits[best] || (hits[k] == hits[best] && grid[k] > grid[best])) best = k;
  return grid[best];
}

}  // namespace stylefill::eval
