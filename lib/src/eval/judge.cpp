#include "stylefill/eval/judge.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace stylefill::eval {

namespace {
constexpr int kNeighbours = 5;
}

const std::vector<JudgeSpec>& judges() {
  static const std::vector<JudgeSpec> all = {
      {"ridge", JudgeKind::ridge, FeatureGroup::all},
      {"ridge-posture", JudgeKind::ridge, FeatureGroup::posture},
      {"ridge-dynamics", JudgeKind::ridge, FeatureGroup::dynamics},
      {"knn", JudgeKind::knn, FeatureGroup::all},
  };
  return all;
}

const std::vector<double>& ridge_grid() {
  static const std::vector<double> grid = {0.01, 0.03, 0.1, 0.3, 1.0, 3.0};
  return grid;
}

Eigen::VectorXd Judge::select(const Eigen::VectorXd& x) const {
  Eigen::VectorXd out(static_cast<Eigen::Index>(indices_.size()));
  for (std::size_t i = 0; i < indices_.size(); ++i) out[static_cast<Eigen::Index>(i)] = x[indices_[i]];
  return out;
}

Judge Judge::train(const JudgeSpec& spec, const std::vector<Eigen::VectorXd>& x, const std::vector<std::string>& labels,
                   int joints, const std::vector<std::string>& groups) {
  Judge j;
  j.spec_ = spec;
  j.indices_ = feature_indices(spec.group, joints);
  j.position_block_ = kPositionBlock(joints);
  std::vector<Eigen::VectorXd> sx;
  sx.reserve(x.size());
  for (const auto& v : x) sx.push_back(j.select(v));
  constexpr double kDefaultRidge = 0.1;
  if (spec.kind == JudgeKind::ridge)
    j.ridge_weight_ = groups.empty() ? kDefaultRidge
                                     : StyleClassifier::choose_ridge(sx, labels, groups, ridge_grid(), kDefaultRidge);
  j.ridge_ = StyleClassifier::train(sx, labels, spec.kind == JudgeKind::ridge ? j.ridge_weight_ : kDefaultRidge);
  if (spec.kind == JudgeKind::knn) {
    const auto& classes = j.ridge_.classes();
    for (std::size_t i = 0; i < sx.size(); ++i) {
      j.points_.push_back(j.ridge_.standardize(sx[i]));
      j.point_class_.push_back(static_cast<int>(std::lower_bound(classes.begin(), classes.end(), labels[i]) - classes.begin()));
    }
  }
  return j;
}

Verdict Judge::judge(const Eigen::VectorXd& x, const std::string& target) const {
  const auto& classes = ridge_.classes();
  const Eigen::VectorXd v = select(x);
  Eigen::VectorXd score;
  if (spec_.kind == JudgeKind::ridge) {
    score = ridge_.scores(v);
  } else {
    // Votes of the k nearest training clips; a tie between classes goes to the class
    // of the nearer neighbour (added as a fraction below one vote).
    const Eigen::VectorXd z = ridge_.standardize(v);
    std::vector<double> d(points_.size());
    for (std::size_t i = 0; i < points_.size(); ++i) d[i] = (points_[i] - z).squaredNorm();
    std::vector<int> idx(points_.size());
    std::iota(idx.begin(), idx.end(), 0);
    const int k = std::min<int>(kNeighbours, static_cast<int>(idx.size()));
    std::partial_sort(idx.begin(), idx.begin() + k, idx.end(),
                      [&](int a, int b) { return d[a] < d[b] || (d[a] == d[b] && a < b); });
    score = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(classes.size()));
    for (int r = 0; r < k; ++r) score[point_class_[idx[r]]] += 1.0 + (k - r) * 1e-3;
  }
  Eigen::Index best = 0;
  for (Eigen::Index c = 1; c < score.size(); ++c)
    if (score[c] > score[best]) best = c;
  Verdict out;
  out.predicted = classes[best];
  const auto it = std::lower_bound(classes.begin(), classes.end(), target);
  const bool known = it != classes.end() && *it == target;
  const Eigen::Index t = it - classes.begin();
  double other = -std::numeric_limits<double>::infinity();
  for (Eigen::Index c = 0; c < score.size(); ++c)
    if (!known || c != t) other = std::max(other, score[c]);
  out.margin = known ? score[t] - other : std::numeric_limits<double>::quiet_NaN();
  return out;
}

double Judge::distance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const {
  const Eigen::VectorXd d = ridge_.standardize(select(a)) - ridge_.standardize(select(b));
  double sum = 0;
  for (std::size_t i = 0; i < indices_.size(); ++i)
    if (indices_[i] < position_block_) sum += d[static_cast<Eigen::Index>(i)] * d[static_cast<Eigen::Index>(i)];
  return std::sqrt(sum);
}

}  // namespace stylefill::eval
