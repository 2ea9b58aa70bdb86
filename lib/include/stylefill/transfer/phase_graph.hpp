#pragma once
// The phase part of Eq. 8 as an exact solver. With squared terms, Eq. 8's phases
// decouple from its magnitudes, and per frequency bin the correction δ = A' − A solves
//   minimize  λa Σ_i δ_i² + λb Σ_i Σ_{j∈N(i)} (δ_i − δ_j − e_ij)²,
// where N(i) are the DOFs of i's joint, its parent and its children, and e_ij is the
// wrapped phase-difference error. Setting the gradient to zero gives the SPD system
//   (λa I + 2 λb L) δ = 2 λb Σ_{j∈N(i)} e_ij    (L: the DOF graph's Laplacian),
// factorised once per skeleton (D×D, dense Cholesky: D is ~100) and solved per bin.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <utility>
#include <vector>

#include "stylefill/motion/motion.hpp"

namespace stylefill::transfer {

class PhaseGraph {
 public:
  // Edges between DOFs of the same, parent and child joints of `layout`.
  PhaseGraph(const motion::Skeleton& skeleton, const std::vector<motion::DofInfo>& layout, double lambda_a,
             double lambda_b);

  int dofs() const { return dofs_; }
  // Unordered edges (i < j); e_ij for an edge is indexed like this list.
  const std::vector<std::pair<int, int>>& edges() const { return edges_; }

  // δ minimising the objective for edge errors `e` (e[k] = e_ij of edges()[k]).
  void solve(const Eigen::VectorXd& e, Eigen::VectorXd& delta) const;
  // The objective itself (each unordered edge counted twice, as in Eq. 8's sum over i).
  double objective(const Eigen::VectorXd& delta, const Eigen::VectorXd& e) const;
  // Its gradient, for checking the solver by gradient descent.
  void gradient(const Eigen::VectorXd& delta, const Eigen::VectorXd& e, Eigen::VectorXd& g) const;

 private:
  int dofs_ = 0;
  double la_ = 1, lb_ = 1;
  std::vector<std::pair<int, int>> edges_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

}  // namespace stylefill::transfer
