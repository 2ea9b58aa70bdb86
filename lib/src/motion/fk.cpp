#include "stylefill/motion/fk.hpp"

#include <algorithm>
#include <cassert>
#include <limits>

#include "stylefill/motion/euler.hpp"

namespace stylefill::motion {

Eigen::Matrix3d local_rotation(const Animation& anim, int joint, int frame) {
  const Skeleton& sk = *anim.skeleton;
  Eigen::Matrix3d R;
  bool first = true;  // the first rotation is R itself: no product with the identity
  const int begin = sk.channel_begin(joint);
  const auto chans = sk.channels(joint);
  for (std::size_t k = 0; k < chans.size(); ++k)
    if (bvh::is_rotation(chans[k])) {
      const Eigen::Matrix3d Rk = axis_rotation(bvh::channel_axis(chans[k]), anim.at(begin + static_cast<int>(k), frame));
      R = first ? Rk : Eigen::Matrix3d(R * Rk);
      first = false;
    }
  return first ? Eigen::Matrix3d::Identity() : R;
}

Eigen::Vector3d local_translation(const Animation& anim, int joint, int frame) {
  const Skeleton& sk = *anim.skeleton;
  Eigen::Vector3d t = sk.joint(joint).offset;
  const int begin = sk.channel_begin(joint);
  const auto chans = sk.channels(joint);
  for (std::size_t k = 0; k < chans.size(); ++k)
    if (!bvh::is_rotation(chans[k])) t[bvh::channel_axis(chans[k])] = anim.at(begin + static_cast<int>(k), frame);
  return t;
}

namespace {

// One joint's world transform from its parent's (already computed) at `frame`: the
// step FkJob and chain_transforms share, so both give the same numbers.
void joint_step(const Animation& anim, int j, int frame, Eigen::Vector3d* pos, Eigen::Matrix3d* rot) {
  const Eigen::Matrix3d Rl = local_rotation(anim, j, frame);
  const Eigen::Vector3d tl = local_translation(anim, j, frame);
  const int p = anim.skeleton->parent(j);
  if (p < 0) {
    rot[j] = Rl;
    pos[j] = tl;
  } else {
    rot[j] = rot[p] * Rl;
    pos[j] = rot[p] * tl + pos[p];
  }
}

}  // namespace

Status FkJob::validate() const {
  if (!animation || !animation->skeleton) return make_error(ErrorCode::internal, "FK job: no animation or skeleton");
  if (first_frame < 0 || frame_count < 0 || first_frame > animation->frame_count - frame_count)
    return make_error(ErrorCode::internal, "FK job: frames " + std::to_string(first_frame) + " + " +
                                               std::to_string(frame_count) + " lie outside the clip's " +
                                               std::to_string(animation->frame_count));
  const std::size_t need = static_cast<std::size_t>(frame_count) * animation->skeleton->joint_count();
  if (positions.size() < need || (!rotations.empty() && rotations.size() < need))
    return make_error(ErrorCode::internal, "FK job: the output spans hold fewer than " + std::to_string(need) +
                                               " entries (frames × joints)");
  return {};
}

void FkJob::run() const {
  assert(validate().ok());
  const Skeleton& sk = *animation->skeleton;
  const int J = sk.joint_count();
  // World rotations are needed for the chain even when the caller does not want them:
  // the caller's span holds them, else a stack buffer (skeletons of up to 64 joints;
  // larger ones allocate once per frame).
  for (int f = 0; f < frame_count; ++f) {
    const int frame = first_frame + f;
    Eigen::Vector3d* pos = positions.data() + static_cast<std::size_t>(f) * J;
    Eigen::Matrix3d local_buf[64];
    std::vector<Eigen::Matrix3d> heap_buf;
    Eigen::Matrix3d* rot;
    if (!rotations.empty()) {
      rot = rotations.data() + static_cast<std::size_t>(f) * J;
    } else if (J <= 64) {
      rot = local_buf;
    } else {
      heap_buf.resize(J);
      rot = heap_buf.data();
    }
    for (int j = 0; j < J; ++j) joint_step(*animation, j, frame, pos, rot);
  }
}

std::vector<int> ancestor_chain(const Skeleton& sk, int joint) {
  std::vector<int> chain;
  for (int j = joint; j >= 0; j = sk.parent(j)) chain.push_back(j);
  std::reverse(chain.begin(), chain.end());
  return chain;
}

void chain_transforms(const Animation& anim, int frame, std::span<const int> chain,
                      std::span<Eigen::Vector3d> positions, std::span<Eigen::Matrix3d> rotations) {
  for (int j : chain) joint_step(anim, j, frame, positions.data(), rotations.data());
}

std::vector<Eigen::Vector3d> world_positions(const Animation& anim) {
  const int J = anim.skeleton->joint_count();
  std::vector<Eigen::Vector3d> out(static_cast<std::size_t>(anim.frame_count) * J);
  FkJob job{&anim, 0, anim.frame_count, out, {}};
  job.run();
  return out;
}

std::vector<Eigen::Vector3d> world_positions(const Animation& anim, std::span<const int> joints) {
  const Skeleton& sk = *anim.skeleton;
  const int J = sk.joint_count();
  std::vector<char> wanted(J, 0);
  for (int j : joints) {
    assert(j >= 0 && j < J);
    for (int a = j; a >= 0 && !wanted[a]; a = sk.parent(a)) wanted[a] = 1;
  }
  // Depth-first order: a parent comes before its children, so ascending order is a
  // valid evaluation order.
  std::vector<int> order;
  for (int j = 0; j < J; ++j)
    if (wanted[j]) order.push_back(j);
  std::vector<Eigen::Vector3d> out(static_cast<std::size_t>(anim.frame_count) * J,
                                   Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()));
  std::vector<Eigen::Matrix3d> rot(J);
  for (int f = 0; f < anim.frame_count; ++f)
    chain_transforms(anim, f, order, std::span<Eigen::Vector3d>(out.data() + static_cast<std::size_t>(f) * J, J), rot);
  return out;
}

namespace {
bool position_varies(const Animation& anim, int joint) {
  const Skeleton& sk = *anim.skeleton;
  const auto chans = sk.channels(joint);
  for (std::size_t k = 0; k < chans.size(); ++k) {
    if (bvh::is_rotation(chans[k])) continue;
    const auto sig = anim.channel(sk.channel_begin(joint) + static_cast<int>(k));
    const auto [lo, hi] = std::minmax_element(sig.begin(), sig.end());
    if (*hi - *lo > 1e-9) return true;
  }
  return false;
}
}  // namespace

std::vector<bool> root_path_joints(const Animation& anim) {
  const Skeleton& sk = *anim.skeleton;
  const int J = sk.joint_count();
  int moving = -1;
  for (int j = 0; j < J && moving < 0; ++j)
    if (position_varies(anim, j)) moving = j;
  std::vector<bool> excluded(J, false);
  if (J > 0) excluded[0] = true;
  for (int j = moving; j >= 0; j = sk.parent(j)) excluded[j] = true;
  return excluded;
}

double skeleton_height(const Animation& anim) {
  const Skeleton& sk = *anim.skeleton;
  const int J = sk.joint_count();
  // Bones: each joint's translation from its parent at frame 0, except the moving
  // root translation (the first joint whose position channels vary, and above).
  std::vector<double> bone(J, 0.0);
  const std::vector<bool> excluded = root_path_joints(anim);
  for (int j = 0; j < J; ++j)
    if (!excluded[j]) bone[j] = local_translation(anim, j, 0).norm();
  // Tree diameter by one reverse pass: longest downward path per joint, and the best
  // sum of two branches meeting at a joint.
  std::vector<double> down(J, 0.0);
  for (int j = 0; j < J; ++j)
    if (sk.joint(j).end_site) down[j] = sk.joint(j).end_site->norm();
  std::vector<double> second(J, 0.0);
  for (int j = 0; j < J; ++j) second[j] = 0.0;
  double best = 0.0;
  for (int j = J - 1; j >= 0; --j) {
    best = std::max(best, down[j] + second[j]);
    const int p = sk.parent(j);
    if (p < 0) continue;
    const double via = down[j] + bone[j];
    if (via > down[p]) {
      second[p] = down[p];
      down[p] = via;
    } else if (via > second[p]) {
      second[p] = via;
    }
  }
  return best;
}

}  // namespace stylefill::motion
