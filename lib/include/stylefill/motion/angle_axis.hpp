#pragma once
// Eigen's angle-axis conversions and slerp, computed with base/dmath.hpp so that they give
// the same bits on every x86-64 CPU (Eigen's own call libm's sin, cos, acos and atan2).
// The formulas are Eigen 3.4's, term for term.

#include <Eigen/Geometry>

namespace stylefill::motion {

// The rotation of `angle` radians about the unit vector `axis` (Rodrigues).
Eigen::Matrix3d angle_axis_matrix(double angle, const Eigen::Vector3d& axis);
// The angle (radians, in [0, π]) and unit axis of a unit quaternion; axis (1, 0, 0) and
// angle 0 for the identity.
Eigen::AngleAxisd to_angle_axis(const Eigen::Quaterniond& q);
// The same for a rotation matrix (through its quaternion).
Eigen::AngleAxisd to_angle_axis(const Eigen::Matrix3d& R);
// Spherical interpolation from a (t = 0) to b (t = 1) along the shorter arc.
Eigen::Quaterniond slerp(const Eigen::Quaterniond& a, double t, const Eigen::Quaterniond& b);

}  // namespace stylefill::motion
