#pragma once
// Procedural humanoid clips for the demo corpus and for tests with known answers:
// a 19-joint Y-up skeleton (centimetres, Bandai-like Z X Y rotation channels), a few
// actions made of sinusoids, and styles that are exact per-DOF operators
// (mean-posture shifts and amplitude scales), so what a transfer should produce is known.

#include <string>
#include <vector>

#include "stylefill/motion/animation.hpp"
#include "stylefill/motion/motion.hpp"

namespace stylefill::motion {

// The procedural skeleton (shared by every procedural clip).
SkeletonPtr procedural_skeleton();

// Actions: "walk", "wave", "squat", "kick", "march". `take` varies phase and pace a
// little so takes differ. Unknown names are an error.
Result<Animation> procedural_action(const std::string& action, double seconds, double fps, int take = 1);
std::vector<std::string> procedural_actions();

// One edit of a style operator: for DOFs of joints whose name contains `joint_match`
// and (if axis >= 0) whose rotation axis is `axis`: g' = mean + shift + scale·(g − mean).
struct DofEdit {
  std::string joint_match;
  int axis = -1;            // 0/1/2 = X/Y/Z rotation, -1 = every rotation axis
  double mean_shift = 0.0;  // degrees
  double amp_scale = 1.0;
};

struct ProceduralStyle {
  std::string name;
  std::vector<DofEdit> edits;
};

// Styles used by the demo: "proud", "tired", "angry".
std::vector<ProceduralStyle> procedural_styles();
Result<ProceduralStyle> procedural_style(const std::string& name);

// Applies a style operator to a clip's DOFs (root path and heading untouched).
Result<Animation> apply_style(const Animation& anim, const ProceduralStyle& style);

}  // namespace stylefill::motion
