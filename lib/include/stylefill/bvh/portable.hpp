#pragma once
// The portable form of a BVH document, which additive readers (three.js BVHLoader:
// translation = OFFSET + position channels) and replacing readers (Blender, our FK:
// the position channels replace the OFFSET) play the same way. A documented,
// lossless transform of the world positions: rotations and their order are untouched.
// Joint names that readers binding tracks by name would misread are renamed, one to one.

#include <string>
#include <string_view>
#include <vector>

#include "stylefill/base/result.hpp"
#include "stylefill/bvh/document.hpp"

namespace stylefill::bvh {

// What make_portable changed.
struct PortableReport {
  int folded = 0;  // non-root joints whose constant position channels became their OFFSET
  int zeroed = 0;  // joints that keep position channels (the root, or moving ones) with OFFSET 0 0 0
};

// Returns `doc` in the portable form:
//   - a non-root joint whose position channels are constant over the clip (every value
//     within 1e-10 x max(1, |value|) of the first frame's) gets them folded into its
//     OFFSET, and the channels are dropped;
//   - the root, and any joint whose position channels move, keeps them with OFFSET
//     0 0 0; a missing axis among them is added as a channel holding the OFFSET's
//     value, so that no reader has to guess it.
// Joints without position channels, End Sites, names and frame time are unchanged.
// `doc` must be valid (BvhDocument::validate()).
BvhDocument make_portable(const BvhDocument& doc, PortableReport* report = nullptr);

// True when no reader convention matters for `doc`: every joint with position
// channels has all three and OFFSET 0 0 0 (what make_portable produces).
bool is_portable(const BvhDocument& doc);

// Whether readers that bind animation tracks by name read `c` as property-path syntax
// (three.js's PropertyBinding binds "mixamorig:Hips.quaternion" to a node "Hips"):
// one of ': . / [ ] \\'.
bool is_binding_syntax(char c);

// `name` as the portable form writes it: every binding-syntax character becomes '_'
// ("mixamorig:Hips" -> "mixamorig_Hips"); a name without one is unchanged.
std::string portable_joint_name(std::string_view name);

// A joint the portable form renames.
struct JointRename {
  std::string stored;    // its name in the corpus and in the plain export
  std::string portable;  // portable_joint_name(stored)
};

// The joints of `doc` that portable_joint_name renames, in joint order. One to one:
// two joints that would get the same name (e.g. "a:b" and "a_b") are a validation error
// (file doc.source) naming both, as is a name joint_name_problem refuses.
Result<std::vector<JointRename>> portable_joint_names(const BvhDocument& doc);

// One clip as the portable export writes it, and the joints it renamed.
struct PortableClip {
  BvhDocument doc;
  std::vector<JointRename> renamed;
};

// make_portable(doc) with the names of portable_joint_names, or its collision error.
Result<PortableClip> portable_clip(const BvhDocument& doc, PortableReport* report = nullptr);

}  // namespace stylefill::bvh
