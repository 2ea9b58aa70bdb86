#pragma once
// Posture descriptors that mean the same thing for any action of a humanoid: how far the
// trunk and head lean forward, how bent the elbows and knees are, where the hands are
// (height, forward, out to the side), how wide the stance is, how high the pelvis is.
// Found from the skeleton's topology (motion/body_parts.hpp), never from joint names;
// heights and distances are in skeleton heights, leans and bends are cosines. They are
// the style's action-invariant description in transfer's PostureGoal::descriptors.

#include <Eigen/Core>
#include <array>
#include <optional>

#include "stylefill/motion/animation.hpp"

namespace stylefill::motion {

// The joints the descriptors read. Each limb is (a, b, c): the joints around its two
// longest consecutive bones (shoulder-elbow-wrist, hip-knee-ankle).
struct PostureRig {
  int pelvis = -1;      // where the legs branch
  int trunk_top = -1;   // where the arms branch
  int head_base = -1, head_end = -1;
  std::array<std::array<int, 3>, 2> arms{}, legs{};
};

// The rig of a humanoid clip's skeleton: two pairs of limbs (the pair whose ends are
// lower at the first frame are the legs) and a single-chain head (the highest). nullopt
// when the topology is not a humanoid's.
std::optional<PostureRig> posture_rig(const Animation& anim, int up_axis);

inline constexpr int kPostureDescriptors = 13;

// The descriptors' means over every `stride`-th frame (stride >= 1). Left and right are
// averaged, so a symmetric change stays symmetric. The heading frame is the pelvis's:
// lateral along the line between the hips, forward = up x lateral.
Eigen::VectorXd posture_descriptors(const Animation& anim, const PostureRig& rig, int up_axis, int stride = 1);

}  // namespace stylefill::motion
