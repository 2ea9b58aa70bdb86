#pragma once
// Euler angles in the BVH convention: rotation channels listed a, b, c (any of the
// six orders of X, Y, Z) mean R = R_a(α) · R_b(β) · R_c(γ), i.e. intrinsic rotations
// applied in listed order. Angles are in degrees.

#include <Eigen/Geometry>
#include <array>

namespace stylefill::motion {

// Degrees per radian (BVH rotation channels are in degrees).
inline constexpr double kDeg = 180.0 / 3.14159265358979323846;


// Axis order, e.g. {2, 0, 1} for "Zrotation Xrotation Yrotation". Axes are distinct.
using EulerOrder = std::array<int, 3>;

// Rotation matrix of one axis (0=X, 1=Y, 2=Z) by `deg` degrees.
Eigen::Matrix3d axis_rotation(int axis, double deg);

// R = R_a(angles[0]) · R_b(angles[1]) · R_c(angles[2]).
Eigen::Matrix3d euler_to_matrix(const EulerOrder& order, const Eigen::Vector3d& angles_deg);

// The Euler triple of `order` for R that is closest (channel by channel, after adding
// multiples of 360°) to `near`. Of the two triples that represent a rotation, picks the
// nearer one, so consecutive frames give a continuous signal (an "Euler filter").
Eigen::Vector3d matrix_to_euler(const EulerOrder& order, const Eigen::Matrix3d& R,
                                const Eigen::Vector3d& near_deg);

// `angle` plus the multiple of 360° that brings it nearest to `reference`.
double unwrap_near(double angle_deg, double reference_deg);

}  // namespace stylefill::motion
