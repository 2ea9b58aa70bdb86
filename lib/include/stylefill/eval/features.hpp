#pragma once
// Time-domain clip features for style recognition and distances (issue: evaluation).
// Joint positions are taken relative to the motion root, in its heading frame, and
// divided by the skeleton height, so features do not depend on where the clip walks,
// which way it faces, or the performer's size. Per joint: mean and standard deviation
// of that relative position (posture and how much it moves), mean and standard
// deviation of its speed (heights/s); plus the root height (mean, std), the mean
// per-frame extent of the body along each axis and the root's mean travel in its
// heading frame (which way it walks relative to where it faces). Then each joint's local (parent-relative)
// rotation: the first two columns of its mean rotation matrix and its mean angular speed
// (rad/s), which read a bent neck or a stiff elbow whatever the bone lengths.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "stylefill/motion/animation.hpp"

namespace stylefill::eval {

// Root-relative joint positions in the heading frame, / height: [frame][joint]; the
// vertical coordinate stays relative to the floor. `root` is the motion root.
struct RelativePositions {
  std::vector<Eigen::Vector3d> p;
  std::vector<Eigen::Matrix3d> unturn;  // per frame: world to the root's heading frame
  int root = 0;
};
RelativePositions root_relative_positions(const motion::Animation& anim, double height, int up_axis = 1);

// The feature vector of a clip (see above): feature_count(joints) values, the position
// block (8·joints + 8) first, then rotation_features.
Eigen::VectorXd clip_features(const motion::Animation& anim, int up_axis = 1);
constexpr int kPositionBlock(int joints) { return 8 * joints + 8; }
constexpr int feature_count(int joints) { return kPositionBlock(joints) + 7 * joints; }

// Per joint: mean local rotation (columns 0 and 1, 6 values) and mean angular speed
// (rad/s); zeros for the motion root `root` and its ancestors (Bandai: joint_Root and
// Hips), whose rotations carry the heading. Length 7·joints.
Eigen::VectorXd rotation_features(const motion::Animation& anim, int root);

}  // namespace stylefill::eval

namespace stylefill::eval {

// Which part of clip_features a judge reads (issue: robustness check).
//  - all
//  - posture:  per-joint mean relative position and mean local rotation, mean root
//              height, mean extent
//  - dynamics: per-joint spread of the relative position, mean and spread of joint
//              speed, mean angular speed, spread of the root height, the root's travel
enum class FeatureGroup { all, posture, dynamics };
std::string to_string(FeatureGroup g);

// The indices of clip_features (for `joints` joints) in group `g`, ascending.
std::vector<int> feature_indices(FeatureGroup g, int joints);

}  // namespace stylefill::eval
