#include "stylefill/eval/features.hpp"

#include <cmath>

#include <Eigen/Geometry>

#include "stylefill/motion/euler.hpp"
#include "stylefill/motion/fk.hpp"
#include "stylefill/motion/motion.hpp"
#include "stylefill/base/dmath.hpp"
#include "stylefill/motion/angle_axis.hpp"

namespace stylefill::eval {

RelativePositions root_relative_positions(const motion::Animation& anim, double height, int up) {
  const int F = anim.frame_count, J = anim.skeleton->joint_count();
  std::vector<Eigen::Vector3d> pos(static_cast<std::size_t>(F) * J);
  std::vector<Eigen::Matrix3d> rot(pos.size());
  motion::FkJob{&anim, 0, F, pos, rot}.run();
  motion::MotionSettings ms;
  ms.up_axis = up;
  ms.rotations = motion::RotationDofs::euler;
  auto m = motion::decompose(anim, ms);
  const int root = m.ok() && m->root_joint >= 0 ? m->root_joint : 0;
  RelativePositions out;
  out.root = root;
  out.p.resize(pos.size());
  for (int f = 0; f < F; ++f) {
    // Heading of the root's world rotation (even when it is constant over the clip).
    const Eigen::Quaterniond q(rot[static_cast<std::size_t>(f) * J + root]);
    const double heading_deg = 2.0 * dmath::atan2(q.vec()[up], q.w()) * 180.0 / 3.14159265358979323846;
    const Eigen::Matrix3d unturn = motion::axis_rotation(up, -heading_deg);
    out.unturn.push_back(unturn);
    const Eigen::Vector3d r = pos[static_cast<std::size_t>(f) * J + root];
    for (int j = 0; j < J; ++j) {
      Eigen::Vector3d p = pos[static_cast<std::size_t>(f) * J + j] - r;
      // Heights stay absolute (relative to the floor is what "crouched" means); the
      // ground plane is relative to the root.
      p[up] = pos[static_cast<std::size_t>(f) * J + j][up];
      out.p[static_cast<std::size_t>(f) * J + j] = unturn * p / height;
    }
  }
  return out;
}

Eigen::VectorXd clip_features(const motion::Animation& anim, int up) {
  const int F = anim.frame_count, J = anim.skeleton->joint_count();
  const double H = std::max(1e-9, motion::skeleton_height(anim));
  const RelativePositions rp = root_relative_positions(anim, H, up);
  const auto& rel = rp.p;
  const auto world = motion::world_positions(anim);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(feature_count(J));
  for (int j = 0; j < J; ++j) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero(), sq = Eigen::Vector3d::Zero();
    for (int f = 0; f < F; ++f) mean += rel[static_cast<std::size_t>(f) * J + j] / F;
    for (int f = 0; f < F; ++f) sq += (rel[static_cast<std::size_t>(f) * J + j] - mean).cwiseAbs2() / F;
    double sm = 0, ss = 0;
    for (int f = 1; f < F; ++f)
      sm += (world[static_cast<std::size_t>(f) * J + j] - world[static_cast<std::size_t>(f - 1) * J + j]).norm() /
            anim.frame_time / H / std::max(1, F - 1);
    for (int f = 1; f < F; ++f) {
      const double s = (world[static_cast<std::size_t>(f) * J + j] - world[static_cast<std::size_t>(f - 1) * J + j]).norm() /
                       anim.frame_time / H;
      ss += (s - sm) * (s - sm) / std::max(1, F - 1);
    }
    x.segment<3>(8 * j) = mean;
    x.segment<3>(8 * j + 3) = sq.cwiseSqrt();
    x[8 * j + 6] = sm;
    x[8 * j + 7] = std::sqrt(ss);
  }
  // Root height and the body's mean extent per axis.
  double hm = 0, hs = 0;
  Eigen::Vector3d extent = Eigen::Vector3d::Zero();
  const int root = rp.root;
  for (int f = 0; f < F; ++f) hm += rel[static_cast<std::size_t>(f) * J + root][up] / F;
  for (int f = 0; f < F; ++f) hs += dmath::pow(rel[static_cast<std::size_t>(f) * J + root][up] - hm, 2) / F;
  for (int f = 0; f < F; ++f) {
    Eigen::Vector3d lo = rel[static_cast<std::size_t>(f) * J], hi = lo;
    for (int j = 1; j < J; ++j) {
      lo = lo.cwiseMin(rel[static_cast<std::size_t>(f) * J + j]);
      hi = hi.cwiseMax(rel[static_cast<std::size_t>(f) * J + j]);
    }
    extent += (hi - lo) / F;
  }
  // The root's mean travel in its own heading frame (heights/s): forward, back or
  // sideways, whichever way the clip faces in the world.
  Eigen::Vector3d travel = Eigen::Vector3d::Zero();
  for (int f = 1; f < F; ++f)
    travel += rp.unturn[static_cast<std::size_t>(f)] *
              (world[static_cast<std::size_t>(f) * J + root] - world[static_cast<std::size_t>(f - 1) * J + root]) /
              anim.frame_time / H / (F - 1);
  x[8 * J] = hm;
  x[8 * J + 1] = std::sqrt(hs);
  x.segment<3>(8 * J + 2) = extent;
  x.segment<3>(8 * J + 5) = travel;
  x.segment(kPositionBlock(J), 7 * J) = rotation_features(anim, rp.root);
  return x;
}

Eigen::VectorXd rotation_features(const motion::Animation& anim, int root) {
  const int F = anim.frame_count, J = anim.skeleton->joint_count();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(7 * J);
  if (F < 1) return x;
  auto above_root = [&](int j) {  // the motion root or one of its ancestors
    for (int k = root; k >= 0; k = anim.skeleton->parent(k))
      if (k == j) return true;
    return false;
  };
  for (int j = 0; j < J; ++j) {
    // The motion root's rotation (and its ancestors') carries the heading: left out,
    // like the world placement; its tilt shows in the root-relative positions.
    if (anim.skeleton->parent(j) < 0 || above_root(j)) continue;
    Eigen::Matrix3d mean = Eigen::Matrix3d::Zero(), prev = motion::local_rotation(anim, j, 0);
    double speed = 0;
    for (int f = 0; f < F; ++f) {
      const Eigen::Matrix3d R = motion::local_rotation(anim, j, f);
      mean += R / F;
      if (f > 0) speed += motion::to_angle_axis(Eigen::Matrix3d(prev.transpose() * R)).angle() / anim.frame_time / (F - 1);
      prev = R;
    }
    x.segment<3>(7 * j) = mean.col(0);
    x.segment<3>(7 * j + 3) = mean.col(1);
    x[7 * j + 6] = speed;
  }
  return x;
}

}  // namespace stylefill::eval

namespace stylefill::eval {

std::string to_string(FeatureGroup g) {
  switch (g) {
    case FeatureGroup::all: return "all";
    case FeatureGroup::posture: return "posture";
    case FeatureGroup::dynamics: return "dynamics";
  }
  return "?";
}

std::vector<int> feature_indices(FeatureGroup g, int J) {
  std::vector<int> out;
  auto posture = [&](int i) {
    if (i >= kPositionBlock(J)) return (i - kPositionBlock(J)) % 7 < 6;  // mean local rotation
    if (i >= 8 * J) return i == 8 * J || (i >= 8 * J + 2 && i < 8 * J + 5);  // root height mean, extents
    return i % 8 < 3;                                                      // mean relative position
  };
  for (int i = 0; i < feature_count(J); ++i)
    if (g == FeatureGroup::all || (g == FeatureGroup::posture) == posture(i)) out.push_back(i);
  return out;
}

}  // namespace stylefill::eval
