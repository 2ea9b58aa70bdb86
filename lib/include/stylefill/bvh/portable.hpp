#pragma once
// The portable form of a BVH document, which additive readers (three.js BVHLoader:
// translation = OFFSET + position channels) and replacing readers (Blender, our FK:
// the position channels replace the OFFSET) play the same way. A documented,
// lossless transform of the world positions: rotations and their order are untouched.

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

}  // namespace stylefill::bvh
