#include "stylefill/transfer/posture_goal.hpp"

#include <Eigen/Cholesky>
#include <vector>

#include "stylefill/motion/fk.hpp"
#include "stylefill/motion/posture.hpp"

namespace stylefill::transfer {

namespace {

// About 60 sampled frames per clip: the descriptors are means.
int stride_for(int frames) { return std::max(1, frames / 60); }

Eigen::VectorXd descriptors_of(const motion::Motion& m, const motion::PostureRig& rig, int up) {
  const motion::Animation a = motion::compose(m);
  return motion::posture_descriptors(a, rig, up, stride_for(m.frame_count));
}

// A database clip's descriptors, on its own rig.
Result<Eigen::VectorXd> clip_descriptors(const motion::Motion& m, int up) {
  const motion::Animation a = motion::compose(m);
  const auto rig = motion::posture_rig(a, up);
  if (!rig) return make_error(ErrorCode::validation, "posture_goal 'descriptors': a database clip is not a humanoid");
  return motion::posture_descriptors(a, *rig, up, stride_for(m.frame_count));
}

}  // namespace

Status solve_posture_goal(const motion::Motion& target, const StyleDb& db, std::span<const double> pair_weights,
                          const TransferSettings& settings, StyleDelta& delta) {
  const int up = settings.motion.up_axis;
  const motion::Animation base_anim = motion::compose(target);
  const auto rig = motion::posture_rig(base_anim, up);
  if (!rig)
    return make_error(ErrorCode::validation,
                      "posture_goal 'descriptors' needs a humanoid skeleton (two pairs of limbs and a head)");
  // Δd*: the weighted mean descriptor change of the pairs.
  const int C = static_cast<int>(db.clips().size());
  std::vector<Eigen::VectorXd> desc(static_cast<std::size_t>(C));
  Eigen::VectorXd goal = Eigen::VectorXd::Zero(motion::kPostureDescriptors);
  double wsum = 0;
  for (std::size_t p = 0; p < db.pairs().size() && p < pair_weights.size(); ++p) {
    const double w = pair_weights[p];
    if (!(w > 0)) continue;
    for (int c : {db.pairs()[p].styled, db.pairs()[p].neutral})
      if (desc[c].size() == 0) {
        SF_ASSIGN(desc[c], clip_descriptors(*db.clips()[c].motion, up));
      }
    goal += w * (desc[db.pairs()[p].styled] - desc[db.pairs()[p].neutral]);
    wsum += w;
  }
  if (!(wsum > 0)) return {};
  goal /= wsum;

  // The DOFs solved for, and the Jacobian by forward differences (1° or 1% of the height).
  std::vector<int> dofs;
  for (int d = 0; d < target.dof_count(); ++d) {
    const motion::DofKind k = target.dofs[d].kind;
    if (delta.present[d] && (k == motion::DofKind::rotation_log || k == motion::DofKind::rotation ||
                             k == motion::DofKind::root_tilt || k == motion::DofKind::root_height))
      dofs.push_back(d);
  }
  if (dofs.empty()) return {};
  const double H = std::max(1e-9, motion::skeleton_height(base_anim));
  const Eigen::VectorXd base = motion::posture_descriptors(base_anim, *rig, up, stride_for(target.frame_count));
  const int n = static_cast<int>(dofs.size());
  Eigen::MatrixXd J(motion::kPostureDescriptors, n);
  motion::Motion moved = target;
  for (int i = 0; i < n; ++i) {
    const int d = dofs[i];
    const double eps = target.dofs[d].kind == motion::DofKind::root_height ? 0.01 * H : 1.0;
    for (double& v : moved.dof(d)) v += eps;
    J.col(i) = (descriptors_of(moved, *rig, up) - base) / eps;
    const auto orig = target.dof(d);
    std::copy(orig.begin(), orig.end(), moved.dof(d).begin());
  }
  Eigen::VectorXd prior(n);
  for (int i = 0; i < n; ++i) prior[i] = delta.dmu[dofs[i]];
  const Eigen::MatrixXd JtJ = J.transpose() * J;
  const double lam = settings.posture_lambda * std::max(1e-12, JtJ.diagonal().mean());
  const Eigen::MatrixXd A = JtJ + lam * Eigen::MatrixXd::Identity(n, n);
  const Eigen::VectorXd x = A.ldlt().solve(J.transpose() * goal + lam * prior);
  for (int i = 0; i < n; ++i) delta.dmu[dofs[i]] = x[i];
  return {};
}

}  // namespace stylefill::transfer
