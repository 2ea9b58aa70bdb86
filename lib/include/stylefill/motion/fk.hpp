#pragma once
// Forward kinematics. A joint's local transform is its translation — the OFFSET, or
// the values of its position channels when it has them (they replace the offset, the
// convention of Bandai-Namco and CMU files) — then its rotation channels in order.

#include <Eigen/Geometry>
#include <span>
#include <vector>

#include "stylefill/base/result.hpp"
#include "stylefill/motion/animation.hpp"

namespace stylefill::motion {

// Local rotation and translation of joint j at frame f.
Eigen::Matrix3d local_rotation(const Animation& anim, int joint, int frame);
Eigen::Vector3d local_translation(const Animation& anim, int joint, int frame);

// A job: world positions of every joint for frames [first, first + count).
// Output is frame-major: positions[(f - first) * joints + j]. No allocation in run().
struct FkJob {
  const Animation* animation = nullptr;
  int first_frame = 0;
  int frame_count = 0;
  std::span<Eigen::Vector3d> positions;   // frame_count * joint_count
  std::span<Eigen::Matrix3d> rotations;   // world rotations; may be empty
  // Checks the job before run(): an animation with a skeleton, frames inside the clip,
  // and spans of at least frame_count × joint_count entries. The error names the mismatch.
  // A caller that sizes the spans from the clip itself (world_positions) meets it by
  // construction; run() asserts it.
  Status validate() const;
  void run() const;
};

// `joint` and its ancestors, root first: the joints whose transforms place it.
std::vector<int> ancestor_chain(const Skeleton& skeleton, int joint);

// FkJob's world rotation and position at one frame for the joints of `chain` only
// (ancestor_chain of a limb's end), the same numbers FkJob computes for them; other
// entries of `positions` and `rotations` (joint_count each) are left as they were.
void chain_transforms(const Animation& anim, int frame, std::span<const int> chain,
                      std::span<Eigen::Vector3d> positions, std::span<Eigen::Matrix3d> rotations);

// World positions of all frames, frame-major (frame * joint_count + joint).
std::vector<Eigen::Vector3d> world_positions(const Animation& anim);

// The same layout, but only `joints` and their ancestors are computed (the same numbers
// as for all joints); every other entry is NaN, so a reader of one shows up. For a
// caller that reads a few joints (feet, root) of every frame.
std::vector<Eigen::Vector3d> world_positions(const Animation& anim, std::span<const int> joints);

// Per joint: true when its translation from the parent is not a bone but the moving
// root path — the root, the first joint whose position channels vary, and its
// ancestors. Bone lengths, heights and stick figures leave these segments out.
std::vector<bool> root_path_joints(const Animation& anim);

// A length scale for tolerances and normalisation: the longest path between two
// joints along the bones at frame 0 (hand to hand or head to toe in a humanoid,
// about its standing height). The translation of the first animated-position joint
// and its ancestors is not a bone and is left out.
double skeleton_height(const Animation& anim);

}  // namespace stylefill::motion
