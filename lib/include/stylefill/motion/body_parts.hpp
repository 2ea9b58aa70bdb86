#pragma once
// Body parts from a skeleton's topology alone, with no joint names: a humanoid splits
// into its trunk, its legs, its arms and its head. Used to learn each part's style
// change from the actions where that part moves alike (transfer/style_delta.hpp).

#include <vector>

#include "stylefill/motion/skeleton.hpp"

namespace stylefill::motion {

// A limb is the subtree of a child of a branching joint (one with ≥ 2 children) that
// holds no branching joint itself; everything else is the trunk. Sibling limbs with the
// same joint count (left and right) form one part, so a symmetric style stays
// symmetric. Returns the part of every joint: 0 is the trunk (also when nothing
// branches), 1.. the limb groups in depth-first order of their first joint.
// Bandai-Namco: trunk = joint_Root, Hips, Spine, Chest; 1 = head (Neck, Head);
// 2 = arms (Shoulder … Hand, both sides); 3 = legs (UpperLeg … Toes, both sides).
// Limitation: a hand with finger joints branches, so such an arm counts as trunk and
// its fingers as the limbs (transfer's blend_parts: limbs, off by default, inherits it).
std::vector<int> body_parts(const Skeleton& skeleton);

}  // namespace stylefill::motion
