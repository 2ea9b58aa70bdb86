#include "stylefill/motion/splice.hpp"

#include <Eigen/Geometry>
#include <cassert>
#include <cmath>

#include "stylefill/motion/euler.hpp"
#include "stylefill/motion/angle_axis.hpp"

namespace stylefill::motion {

namespace {

bool same_layout(const Skeleton& x, const Skeleton& y) {
  if (x.joint_count() != y.joint_count() || x.channel_count() != y.channel_count()) return false;
  for (int j = 0; j < x.joint_count(); ++j) {
    if (x.parent(j) != y.parent(j)) return false;
    const auto cx = x.channels(j), cy = y.channels(j);
    if (!std::equal(cx.begin(), cx.end(), cy.begin(), cy.end())) return false;
  }
  return true;
}

// The joint's rotation channels as (first channel index, Euler order) when there are
// three of distinct axes; otherwise first = -1.
struct EulerJoint {
  int channels[3] = {-1, -1, -1};
  EulerOrder order{};
  bool ok = false;
};
EulerJoint euler_joint(const Skeleton& s, int j) {
  EulerJoint e;
  int n = 0;
  const int begin = s.channel_begin(j);
  const auto ch = s.channels(j);
  for (std::size_t k = 0; k < ch.size(); ++k) {
    if (!bvh::is_rotation(ch[k])) continue;
    if (n == 3) return e;
    e.channels[n] = begin + static_cast<int>(k);
    e.order[n] = bvh::channel_axis(ch[k]);
    ++n;
  }
  e.ok = n == 3 && e.order[0] != e.order[1] && e.order[1] != e.order[2] && e.order[0] != e.order[2];
  return e;
}

}  // namespace

Result<Animation> splice(const Animation& a, const Animation& b, int crossfade, int up_axis) {
  if (!a.skeleton || !b.skeleton || !same_layout(*a.skeleton, *b.skeleton))
    return make_error(ErrorCode::validation, "splice: the two clips have different skeletons or channel layouts");
  if (!(std::abs(a.frame_time - b.frame_time) <= 1e-9 * std::max(a.frame_time, b.frame_time)))
    return make_error(ErrorCode::validation, "splice: frame times differ (" + std::to_string(a.frame_time) + " s and " +
                                                 std::to_string(b.frame_time) + " s)");
  if (crossfade < 0 || crossfade >= std::min(a.frame_count, b.frame_count))
    return make_error(ErrorCode::validation, "splice: a crossfade of " + std::to_string(crossfade) +
                                                 " frames does not fit clips of " + std::to_string(a.frame_count) +
                                                 " and " + std::to_string(b.frame_count) + " frames");
  const Skeleton& s = *a.skeleton;
  const int Ta = a.frame_count, Tb = b.frame_count, T = Ta + Tb - crossfade, C = s.channel_count();
  // Where b's first frame lands: on a's first overlap frame, or (no overlap) one step of
  // a's last velocity past its end, so the root does not stand still for a frame.
  Animation out;
  out.skeleton = a.skeleton;
  out.frame_time = a.frame_time;
  out.frame_count = T;
  out.values.assign(static_cast<std::size_t>(C) * T, 0.0);

  // b moved on the floor: the root's horizontal position channels.
  std::vector<double> shift(static_cast<std::size_t>(C), 0.0);
  const auto root_ch = s.channels(0);
  for (std::size_t k = 0; k < root_ch.size(); ++k)
    if (!bvh::is_rotation(root_ch[k]) && bvh::channel_axis(root_ch[k]) != up_axis) {
      const int c = s.channel_begin(0) + static_cast<int>(k);
      const double land = crossfade > 0 ? a.at(c, Ta - crossfade)
                                        : a.at(c, Ta - 1) + (Ta > 1 ? a.at(c, Ta - 1) - a.at(c, Ta - 2) : 0.0);
      shift[c] = land - b.at(c, 0);
    }
  auto bval = [&](int c, int f) { return b.at(c, f) + shift[c]; };

  for (int c = 0; c < C; ++c)
    for (int f = 0; f < Ta - crossfade; ++f) out.values[static_cast<std::size_t>(c) * T + f] = a.at(c, f);

  // The overlap.
  std::vector<char> slerped(static_cast<std::size_t>(C), 0);
  for (int j = 0; j < s.joint_count(); ++j) {
    const EulerJoint e = euler_joint(s, j);
    if (!e.ok) continue;
    for (int k = 0; k < 3; ++k) slerped[e.channels[k]] = 1;
    for (int i = 0; i < crossfade; ++i) {
      const int fa = Ta - crossfade + i, fo = fa;
      const double w = static_cast<double>(i + 1) / (crossfade + 1);
      const Eigen::Vector3d ea(a.at(e.channels[0], fa), a.at(e.channels[1], fa), a.at(e.channels[2], fa));
      const Eigen::Vector3d eb(bval(e.channels[0], i), bval(e.channels[1], i), bval(e.channels[2], i));
      const Eigen::Quaterniond qa(euler_to_matrix(e.order, ea)), qb(euler_to_matrix(e.order, eb));
      const Eigen::Quaterniond q = slerp(qa, w, qb);
      Eigen::Vector3d near = ea;
      if (fo > 0)
        for (int k = 0; k < 3; ++k) near[k] = out.values[static_cast<std::size_t>(e.channels[k]) * T + fo - 1];
      const Eigen::Vector3d r = matrix_to_euler(e.order, q.toRotationMatrix(), near);
      for (int k = 0; k < 3; ++k) out.values[static_cast<std::size_t>(e.channels[k]) * T + fo] = r[k];
    }
  }
  for (int c = 0; c < C; ++c) {
    if (slerped[c]) continue;
    const bool rot = bvh::is_rotation(s.channel(c));
    for (int i = 0; i < crossfade; ++i) {
      const int f = Ta - crossfade + i;
      const double w = static_cast<double>(i + 1) / (crossfade + 1);
      const double va = a.at(c, f);
      const double vb = rot ? unwrap_near(bval(c, i), va) : bval(c, i);
      out.values[static_cast<std::size_t>(c) * T + f] = (1 - w) * va + w * vb;
    }
  }

  // b after the overlap. A slerped joint's rotations are re-expressed frame by frame as
  // the Euler triple nearest the previous output frame (b may use the other triple of
  // the same rotation); other rotation channels are shifted by whole turns to continue.
  for (int c = 0; c < C; ++c) {
    if (slerped[c]) continue;
    double turns = 0;
    if (bvh::is_rotation(s.channel(c))) {
      const double prev = out.values[static_cast<std::size_t>(c) * T + Ta - 1];
      const double bprev = crossfade > 0 ? bval(c, crossfade - 1) : bval(c, 0);
      turns = 360.0 * std::round((prev - bprev) / 360.0);
    }
    for (int i = crossfade; i < Tb; ++i)
      out.values[static_cast<std::size_t>(c) * T + Ta - crossfade + i] = bval(c, i) + turns;
  }
  for (int j = 0; j < s.joint_count(); ++j) {
    const EulerJoint e = euler_joint(s, j);
    if (!e.ok) continue;
    for (int i = crossfade; i < Tb; ++i) {
      const int fo = Ta - crossfade + i;
      const Eigen::Vector3d eb(b.at(e.channels[0], i), b.at(e.channels[1], i), b.at(e.channels[2], i));
      Eigen::Vector3d near;
      for (int k = 0; k < 3; ++k)
        near[k] = fo > 0 ? out.values[static_cast<std::size_t>(e.channels[k]) * T + fo - 1] : eb[k];
      const Eigen::Vector3d r = matrix_to_euler(e.order, euler_to_matrix(e.order, eb), near);
      for (int k = 0; k < 3; ++k) out.values[static_cast<std::size_t>(e.channels[k]) * T + fo] = r[k];
    }
  }
  return out;
}

Animation slice_frames(const Animation& a, int begin, int end) {
  assert(0 <= begin && begin < end && end <= a.frame_count);
  Animation out;
  out.skeleton = a.skeleton;
  out.frame_time = a.frame_time;
  out.frame_count = end - begin;
  out.values.resize(static_cast<std::size_t>(a.skeleton->channel_count()) * out.frame_count);
  for (int c = 0; c < a.skeleton->channel_count(); ++c)
    std::copy(a.channel(c).begin() + begin, a.channel(c).begin() + end, out.channel(c).begin());
  return out;
}

}  // namespace stylefill::motion
