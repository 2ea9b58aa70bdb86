#pragma once
// Foot plants (paper §4, post-processing): find when each foot is planted in the
// input clip, then remove sliding from the stylized clip during those contacts with
// two-bone analytic IK on hip and knee, blended in and out over a few frames. The
// foot keeps its world orientation. Foot skate is measured as the mean horizontal
// speed of a planted foot joint, in skeleton heights per second.

#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "stylefill/motion/animation.hpp"

namespace stylefill::transfer {

struct FootSettings {
  // Foot joints (the ankle-like joint whose parent is the knee). Empty: found by name:
  // joints containing "foot" or "ankle" (case-insensitive) whose grandparent exists.
  std::vector<std::string> foot_joints;
  int up_axis = 1;
  double height_threshold = 0.06;  // × skeleton height above the foot's lowest point in the clip
  double speed_threshold = 0.25;   // × skeleton height per second, horizontal
  int min_contact_frames = 3;
  int blend_frames = 8;            // frames to blend IK in before and out after a contact
  // The IK's reach saturates smoothly past (1 − soft_reach) of the leg's full extension
  // (hip–ankle distance approaches full extension exponentially instead of clamping),
  // so a stance leg near straight does not snap: a hard clamp's kink is a jerk spike.
  // 0: the hard clamp. Chosen on the dev split with blend_frames (docs/QUALITY.md).
  double soft_reach = 0.03;
  // Half-width of the lift's smoothing: a running maximum and a raised cosine over
  // ±reach_smoothing_seconds each.
  double reach_smoothing_seconds = 0.25;
  // Where a planted foot's lock is beyond reach below its hip (the stylized hips rose or
  // tilted), lift it by what each frame needs, smoothed (a few cm on Bandai; at most to
  // the input foot's floor + height_threshold × skeleton height, past which it trails),
  // so the foot keeps its ground position and rises as onto the toes; false: the foot
  // points at the lock and trails its hip. The root never moves (the pelvis height
  // carries style).
  bool lift_out_of_reach = true;
};

// One leg: foot (ankle), knee = parent(foot), hip = parent(knee).
struct Leg {
  int hip = -1, knee = -1, foot = -1;
  std::string name;
};

// The legs of a skeleton per settings. Joints named in foot_joints must exist.
Result<std::vector<Leg>> find_legs(const motion::Skeleton& skeleton, const FootSettings& settings);

// Per leg, per frame: 1 where the foot is planted.
struct Contacts {
  std::vector<Leg> legs;
  std::vector<std::vector<char>> planted;  // [leg][frame]
  std::vector<std::vector<double>> foot_height;  // [leg][frame], the input's foot height
  int frames_planted() const;
};

// The functions below take the clip's world positions (motion::world_positions,
// frame-major) when the caller has them, so that one FK serves every stage of the
// per-clip pipeline; empty, they compute them. They read the legs' foot joints only,
// so positions of the feet and their ancestors suffice (world_positions(anim, joints)).

Contacts detect_contacts(const motion::Animation& anim, const std::vector<Leg>& legs, const FootSettings& settings,
                                 std::span<const Eigen::Vector3d> positions = {});

// Mean horizontal speed of the planted feet, in skeleton heights per second (0 if no
// contact). `height` is motion::skeleton_height of the clip.
double foot_skate(const motion::Animation& anim, const Contacts& contacts, double height, int up_axis = 1,
                  std::span<const Eigen::Vector3d> positions = {});

// What remove_foot_sliding did beyond pinning feet.
struct FootCleanup {
  int legs_skipped = 0;        // legs without three rotation channels on hip, knee and foot
  double max_foot_lift = 0;    // the largest lift of a planted foot's lock, skeleton heights
};

// World rotations of a leg's hip and knee after two_bone_ik; `solved` is false (and the
// rotations the given ones) for a leg with a bone shorter than 1e-9.
struct LegRotations {
  Eigen::Matrix3d hip, knee;
  bool solved = false;
};

// Analytic two-bone IK: hip at H, knee at K, ankle at A, with world rotations `hip` and
// `knee`; the knee bends in the leg's plane to the hip–target distance (saturating past
// 1 − soft_reach of full extension, ik_reach), then the hip swings the ankle onto the
// line to T. A pure function of its arguments.
LegRotations two_bone_ik(const Eigen::Vector3d& H, const Eigen::Vector3d& K, const Eigen::Vector3d& A,
                         const Eigen::Vector3d& T, const Eigen::Matrix3d& hip, const Eigen::Matrix3d& knee,
                         double soft_reach);

// Pins each planted foot of `anim` at the mean of its positions over the contact
// (height from the input), solving hip/knee by two-bone IK (see FootSettings); legs
// whose hip, knee or foot lack three rotation channels are left alone. `positions` are
// anim's before the cleanup; a leg inside another leg's chain gets them recomputed.
// The root never moves.
FootCleanup remove_foot_sliding(motion::Animation& anim, const Contacts& contacts, const FootSettings& settings,
                        std::span<const Eigen::Vector3d> positions = {});

}  // namespace stylefill::transfer
