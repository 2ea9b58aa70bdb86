#pragma once
// PostureGoal::descriptors (settings.hpp): the style's posture change described in terms
// that mean the same for every action (motion/posture.hpp), then solved for on the
// target's own joints. For the pairs of the style database with blend weights w_p,
//   Δd* = Σ w_p (d(styled_p) − d(neutral_p)) / Σ w_p,
// and the target's posture change x (the mean offsets of its rotation, tilt and height
// DOFs) minimises |J x − Δd*|² + λ' |x − Δμ|², with J the descriptors' Jacobian at the
// target (finite differences through FK), Δμ the spectral change and
// λ' = posture_lambda · mean diag(JᵀJ).

#include <span>

#include "stylefill/transfer/settings.hpp"
#include "stylefill/transfer/style_db.hpp"
#include "stylefill/transfer/style_delta.hpp"

namespace stylefill::transfer {

// Replaces delta.dmu on the target's rotation, tilt and height DOFs. A skeleton that is
// not a humanoid (motion::posture_rig) is a validation error naming the setting.
Status solve_posture_goal(const motion::Motion& target, const StyleDb& db, std::span<const double> pair_weights,
                          const TransferSettings& settings, StyleDelta& delta);

}  // namespace stylefill::transfer
