#pragma once
// Quality metrics of the evaluation, each with a known answer tested:
//  - NPSS (normalised power spectrum similarity) per DOF, weighted by the real clip's
//    power: 1 − EMD between the two normalised power spectra on a common frequency
//    grid, divided by its maximum; identical clips give 1.
//  - DTW-aligned joint position error: mean joint distance (root-relative, heading
//    frame) along the DTW path, in the clip's length unit and in % of skeleton height.
//  - Jerk: mean magnitude of the third difference of world joint positions, in
//    skeleton heights per s³.
//  - Bone-length deviation: max |length − length in the reference| / height.

#include <span>

#include "stylefill/motion/animation.hpp"
#include "stylefill/motion/motion.hpp"

namespace stylefill::eval {

double npss(const motion::Motion& a, const motion::Motion& real);

struct JointError {
  double mean = 0;          // length units (cm for Bandai)
  double percent_height = 0;
};
JointError dtw_joint_error(const motion::Animation& a, const motion::Animation& real);

double jerk(const motion::Animation& anim);
// Foot skate (heights/s) with contacts detected on the clip itself and the default foot
// settings: what a viewer of the clip sees, comparable between real and synthesized
// clips. 0 when no legs are found.
double own_contact_skate(const motion::Animation& anim);
// Low-foot speed (heights/s): wherever a foot is low, within kLowFoot skeleton heights
// above the lowest foot point of the clip, its mean horizontal speed. Read on the
// clip's own frames, with no contact detection that a cleanup could have pinned. 0 when
// no legs are found or no foot is ever low.
constexpr double kLowFoot = 0.03;
double low_foot_speed(const motion::Animation& anim);
// Hover (heights): on the frames where `input`'s feet are planted (its own contacts),
// the mean height of `output`'s foot above the input's. Positive when the output's
// planted feet float. 0 when no legs or no contacts are found.
double planted_foot_height(const motion::Animation& output, const motion::Animation& input);
double bone_length_deviation(const motion::Animation& anim, const motion::Animation& reference);
int non_finite_count(const motion::Animation& anim);

}  // namespace stylefill::eval
