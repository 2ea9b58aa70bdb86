#include "stylefill/motion/euler.hpp"
#include "stylefill/base/dmath.hpp"

#include <cmath>
#include <numbers>

namespace stylefill::motion {

namespace {

// +1 for an even permutation of (0, 1, 2), -1 for an odd one.
double parity(const EulerOrder& o) { return ((o[1] - o[0] + 3) % 3 == 1) ? 1.0 : -1.0; }

double distance2(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return (a - b).squaredNorm(); }
}  // namespace

Eigen::Matrix3d axis_rotation(int axis, double deg) {
  // The elementary rotation, written out (AngleAxis::toRotationMatrix does the general
  // axis's arithmetic for it, in the FK's innermost loop).
  const double a = deg / kDeg, c = dmath::cos(a), s = dmath::sin(a);
  Eigen::Matrix3d R;
  switch (axis) {
    case 0: R << 1, 0, 0, 0, c, -s, 0, s, c; break;
    case 1: R << c, 0, s, 0, 1, 0, -s, 0, c; break;
    default: R << c, -s, 0, s, c, 0, 0, 0, 1; break;
  }
  return R;
}

Eigen::Matrix3d euler_to_matrix(const EulerOrder& order, const Eigen::Vector3d& angles_deg) {
  return axis_rotation(order[0], angles_deg[0]) * axis_rotation(order[1], angles_deg[1]) *
         axis_rotation(order[2], angles_deg[2]);
}

double unwrap_near(double angle_deg, double reference_deg) {
  return angle_deg + 360.0 * std::round((reference_deg - angle_deg) / 360.0);
}

Eigen::Vector3d matrix_to_euler(const EulerOrder& order, const Eigen::Matrix3d& R,
                                const Eigen::Vector3d& near_deg) {
  const int i = order[0], j = order[1], k = order[2];
  const double sign = parity(order);
  const double sb = std::clamp(sign * R(i, k), -1.0, 1.0);
  const double b = dmath::asin(sb);
  Eigen::Vector3d first;
  if (std::sqrt(std::max(0.0, 1.0 - sb * sb)) < 1e-9) {
    // Gimbal lock: only a ± c is defined. Keep the first angle where it was and
    // solve the last one exactly from R_k(c) = R_j(b)^T R_i(a)^T R.
    const double a = near_deg[0];
    const Eigen::Matrix3d M = axis_rotation(j, b * kDeg).transpose() * axis_rotation(i, a).transpose() * R;
    const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
    const double c = dmath::atan2(M(k2, k1), M(k1, k1));
    first = {a, b * kDeg, c * kDeg};
    first[1] = unwrap_near(first[1], near_deg[1]);
    first[2] = unwrap_near(first[2], near_deg[2]);
    return first;
  }
  const double a = dmath::atan2(-sign * R(j, k), R(k, k));
  const double c = dmath::atan2(-sign * R(i, j), R(i, i));
  first = {a * kDeg, b * kDeg, c * kDeg};
  // The other triple of the same rotation: (a + 180, 180 - b, c + 180).
  Eigen::Vector3d second{first[0] + 180.0, 180.0 - first[1], first[2] + 180.0};
  for (int n = 0; n < 3; ++n) {
    first[n] = unwrap_near(first[n], near_deg[n]);
    second[n] = unwrap_near(second[n], near_deg[n]);
  }
  return distance2(second, near_deg) < distance2(first, near_deg) ? second : first;
}

}  // namespace stylefill::motion
