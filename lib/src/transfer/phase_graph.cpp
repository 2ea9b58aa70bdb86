#include "stylefill/transfer/phase_graph.hpp"

#include <cassert>

namespace stylefill::transfer {

PhaseGraph::PhaseGraph(const motion::Skeleton& sk, const std::vector<motion::DofInfo>& layout, double lambda_a,
                       double lambda_b)
    : dofs_(static_cast<int>(layout.size())), la_(lambda_a), lb_(lambda_b) {
  auto related = [&](int ja, int jb) { return ja == jb || sk.parent(ja) == jb || sk.parent(jb) == ja; };
  for (int i = 0; i < dofs_; ++i)
    for (int j = i + 1; j < dofs_; ++j)
      if (related(layout[i].joint, layout[j].joint)) edges_.push_back({i, j});
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(dofs_, dofs_) * la_;
  for (auto [i, j] : edges_) {
    M(i, i) += 2 * lb_;
    M(j, j) += 2 * lb_;
    M(i, j) -= 2 * lb_;
    M(j, i) -= 2 * lb_;
  }
  llt_.compute(M);
  assert(llt_.info() == Eigen::Success);
}

void PhaseGraph::solve(const Eigen::VectorXd& e, Eigen::VectorXd& delta) const {
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(dofs_);
  for (std::size_t k = 0; k < edges_.size(); ++k) {
    rhs[edges_[k].first] += 2 * lb_ * e[k];
    rhs[edges_[k].second] -= 2 * lb_ * e[k];
  }
  delta = llt_.solve(rhs);
}

double PhaseGraph::objective(const Eigen::VectorXd& delta, const Eigen::VectorXd& e) const {
  double E = la_ * delta.squaredNorm();
  for (std::size_t k = 0; k < edges_.size(); ++k) {
    const double r = delta[edges_[k].first] - delta[edges_[k].second] - e[k];
    E += 2 * lb_ * r * r;
  }
  return E;
}

void PhaseGraph::gradient(const Eigen::VectorXd& delta, const Eigen::VectorXd& e, Eigen::VectorXd& g) const {
  g = 2 * la_ * delta;
  for (std::size_t k = 0; k < edges_.size(); ++k) {
    const double r = delta[edges_[k].first] - delta[edges_[k].second] - e[k];
    g[edges_[k].first] += 4 * lb_ * r;
    g[edges_[k].second] -= 4 * lb_ * r;
  }
}

}  // namespace stylefill::transfer
