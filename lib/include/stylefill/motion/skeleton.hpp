#pragma once
// The runtime skeleton: immutable and flat. Joints are in depth-first order with a
// parent index array (root = -1, parent < child), so every per-joint pass is a
// forward loop. Built and validated by Skeleton::create (or motion/builder.hpp).

#include <Eigen/Core>
#include <array>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "stylefill/base/result.hpp"
#include "stylefill/bvh/channel.hpp"

namespace stylefill::motion {

using bvh::Channel;

// One joint as given to Skeleton::create. Offsets are in the clip's length unit.
struct JointDesc {
  std::string name;
  int parent = -1;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  std::vector<Channel> channels;              // animated channels, in BVH order
  std::optional<Eigen::Vector3d> end_site;    // End Site offset, if any
};

class Skeleton {
 public:
  // Validates (one root first; depth-first order: each joint's parent is the joint
  // before it or one of that joint's ancestors; unique non-empty names; no channel
  // listed twice) and freezes the description. `source` names it in errors.
  static Result<std::shared_ptr<const Skeleton>> create(std::vector<JointDesc> joints,
                                                        const std::string& source = {});

  int joint_count() const { return static_cast<int>(joints_.size()); }
  int channel_count() const { return channel_count_; }
  const JointDesc& joint(int j) const { return joints_[j]; }
  int parent(int j) const { return joints_[j].parent; }
  std::span<const int> parents() const { return parents_; }
  // Index of joint j's first channel in a frame's channel vector.
  int channel_begin(int j) const { return channel_begin_[j]; }
  std::span<const Channel> channels(int j) const { return joints_[j].channels; }
  // Joint index by exact name, or -1.
  int find(std::string_view name) const;
  // Joint that owns channel c, and c's kind.
  int channel_joint(int c) const { return channel_joint_[c]; }
  Channel channel(int c) const { return channel_kind_[c]; }

 private:
  Skeleton() = default;
  std::vector<JointDesc> joints_;
  std::vector<int> parents_;
  std::vector<int> channel_begin_;
  std::vector<int> channel_joint_;
  std::vector<Channel> channel_kind_;
  int channel_count_ = 0;
};

using SkeletonPtr = std::shared_ptr<const Skeleton>;

// Where a joint's channels are: its rotation channels in BVH order (with their Euler
// order when there are exactly three on distinct axes), and its position channels by
// axis (-1 where absent). Indices are into a frame's channel vector.
struct JointChannels {
  std::vector<int> rotations;
  std::array<int, 3> order{0, 1, 2};  // axes of `rotations`, when euler3 (motion::EulerOrder)
  bool euler3 = false;                // exactly three rotation channels on distinct axes
  std::array<int, 3> position{-1, -1, -1};
  int position_count = 0;
};

JointChannels joint_channels(const Skeleton& skeleton, int joint);

}  // namespace stylefill::motion
