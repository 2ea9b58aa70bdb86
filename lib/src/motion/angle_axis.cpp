#include "stylefill/motion/angle_axis.hpp"

#include "stylefill/base/dmath.hpp"

#include <cmath>
#include <limits>

namespace stylefill::motion {

Eigen::Matrix3d angle_axis_matrix(double angle, const Eigen::Vector3d& axis) {
  double s, c;
  dmath::sincos(angle, s, c);
  const Eigen::Vector3d sin_axis = s * axis, cos1_axis = (1.0 - c) * axis;
  Eigen::Matrix3d R;
  double t = cos1_axis.x() * axis.y();
  R(0, 1) = t - sin_axis.z();
  R(1, 0) = t + sin_axis.z();
  t = cos1_axis.x() * axis.z();
  R(0, 2) = t + sin_axis.y();
  R(2, 0) = t - sin_axis.y();
  t = cos1_axis.y() * axis.z();
  R(1, 2) = t - sin_axis.x();
  R(2, 1) = t + sin_axis.x();
  R.diagonal() = cos1_axis.cwiseProduct(axis).array() + c;
  return R;
}

Eigen::AngleAxisd to_angle_axis(const Eigen::Quaterniond& q) {
  double n = q.vec().norm();
  if (n < std::numeric_limits<double>::epsilon()) n = q.vec().stableNorm();
  if (n == 0) return Eigen::AngleAxisd(0.0, Eigen::Vector3d::UnitX());
  const double angle = 2.0 * dmath::atan2(n, std::abs(q.w()));
  if (q.w() < 0) n = -n;
  return Eigen::AngleAxisd(angle, q.vec() / n);
}

Eigen::AngleAxisd to_angle_axis(const Eigen::Matrix3d& R) { return to_angle_axis(Eigen::Quaterniond(R)); }

Eigen::Quaterniond slerp(const Eigen::Quaterniond& a, double t, const Eigen::Quaterniond& b) {
  const double one = 1.0 - std::numeric_limits<double>::epsilon();
  const double d = a.dot(b), abs_d = std::abs(d);
  double scale0, scale1;
  if (abs_d >= one) {
    scale0 = 1.0 - t;
    scale1 = t;
  } else {
    const double theta = dmath::acos(abs_d), sin_theta = dmath::sin(theta);
    scale0 = dmath::sin((1.0 - t) * theta) / sin_theta;
    scale1 = dmath::sin(t * theta) / sin_theta;
  }
  if (d < 0) scale1 = -scale1;
  return Eigen::Quaterniond(scale0 * a.coeffs() + scale1 * b.coeffs());
}

}  // namespace stylefill::motion
