#pragma once
// One clip as the npz export's per-frame arrays (also what the Python module returns),
// and the running moments its normalisation statistics are made of.

#include <cstdint>
#include <string>
#include <vector>

#include "stylefill/motion/animation.hpp"
#include "stylefill/transfer/foot_plants.hpp"

namespace stylefill::dataset {

// Frame-major arrays of one clip (F frames, J joints, L legs).
struct ClipArrays {
  std::vector<double> rotations;     // F × J × 4: local rotation (w, x, y, z), unit, continuous in time
  std::vector<double> translations;  // F × J × 3: local translation (OFFSET or position channels)
  std::vector<double> root;          // F × 3: world position of the root joint
  std::vector<char> contacts;        // F × L: 1 where the foot is planted (detect_contacts)
};

// The arrays of `anim`. A non-finite value is a validation error naming `where`.
Result<ClipArrays> clip_arrays(const motion::Animation& anim, int root_joint, const std::vector<transfer::Leg>& legs,
                               const transfer::FootSettings& feet, const std::string& where);

// The root joint the export's root path follows: the first joint, in depth-first order,
// with two or more children (the pelvis of a humanoid), else the skeleton's root.
int root_joint_of(const motion::Skeleton& skeleton);

// Count, mean and sum of squared deviations per component (Chan et al.'s pairwise
// update), so clips combine in a fixed order into the same bits.
struct Moments {
  double n = 0;
  std::vector<double> mean, m2;
  explicit Moments(std::size_t dims = 0) : mean(dims, 0.0), m2(dims, 0.0) {}
  void add(const Moments& other);
  std::vector<double> stddev() const;  // population standard deviation; 0 when n = 0
};

// Moments of the rotation components (J × 4 per frame) and of the root velocity
// (world units per second, from consecutive frames; F − 1 samples).
Moments rotation_moments(const ClipArrays& a, int joints);
Moments root_velocity_moments(const ClipArrays& a, double frame_time);

}  // namespace stylefill::dataset
