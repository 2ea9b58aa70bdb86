#include "stylefill/motion/skeleton.hpp"

#include <array>
#include <unordered_set>
#include <vector>

namespace stylefill::motion {

Result<SkeletonPtr> Skeleton::create(std::vector<JointDesc> joints, const std::string& source) {
  auto fail = [&](const std::string& msg) { return make_error(ErrorCode::validation, msg, source); };
  if (joints.empty()) return fail("skeleton has no joints");
  if (joints[0].parent != -1) return fail("the first joint must be the root");
  std::unordered_set<std::string> names;
  auto sk = std::shared_ptr<Skeleton>(new Skeleton());
  // Depth-first (pre-order) means each joint's parent is the joint before it or one of
  // that joint's ancestors: the path from the root to the previous joint is a stack,
  // and a joint's parent must be on it (the writer closes BVH blocks by this order).
  std::vector<int> path;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const JointDesc& j = joints[i];
    if (j.name.empty()) return fail("joint " + std::to_string(i) + " has no name");
    if (!names.insert(j.name).second) return fail("duplicate joint name '" + j.name + "'");
    if (i > 0 && (j.parent < 0 || j.parent >= static_cast<int>(i)))
      return fail("joint '" + j.name + "' must come after its parent (depth-first order)");
    while (!path.empty() && path.back() != j.parent) path.pop_back();
    if (i > 0 && path.empty())
      return fail("joint '" + j.name + "' is not in depth-first order: its parent '" + joints[j.parent].name +
                  "' was closed by a joint before it");
    path.push_back(static_cast<int>(i));
    std::array<int, 6> seen{};
    for (Channel c : j.channels)
      if (++seen[static_cast<int>(c)] > 1)
        return fail("joint '" + j.name + "' lists channel " + std::string(bvh::channel_name(c)) + " twice");
    if (!j.offset.allFinite() || (j.end_site && !j.end_site->allFinite()))
      return fail("joint '" + j.name + "' has a non-finite offset");
    sk->parents_.push_back(j.parent);
    sk->channel_begin_.push_back(sk->channel_count_);
    for (Channel c : j.channels) {
      sk->channel_joint_.push_back(static_cast<int>(i));
      sk->channel_kind_.push_back(c);
    }
    sk->channel_count_ += static_cast<int>(j.channels.size());
  }
  sk->joints_ = std::move(joints);
  return SkeletonPtr(std::move(sk));
}

int Skeleton::find(std::string_view name) const {
  for (int j = 0; j < joint_count(); ++j)
    if (joints_[j].name == name) return j;
  return -1;
}

JointChannels joint_channels(const Skeleton& sk, int j) {
  JointChannels jc;
  const auto chans = sk.channels(j);
  for (std::size_t k = 0; k < chans.size(); ++k) {
    const int c = sk.channel_begin(j) + static_cast<int>(k);
    if (bvh::is_rotation(chans[k])) {
      jc.rotations.push_back(c);
    } else {
      jc.position[bvh::channel_axis(chans[k])] = c;
      ++jc.position_count;
    }
  }
  if (jc.rotations.size() == 3) {
    for (int n = 0; n < 3; ++n) jc.order[n] = bvh::channel_axis(sk.channel(jc.rotations[n]));
    jc.euler3 = jc.order[0] != jc.order[1] && jc.order[1] != jc.order[2] && jc.order[0] != jc.order[2];
  }
  return jc;
}

}  // namespace stylefill::motion
