#pragma once
// Joining two clips of one skeleton into one, and cutting a clip to a frame range: the
// heterogeneous benchmark's inputs (a neutral walk that turns into a bow) and its
// segments (eval/heterogeneous.hpp).

#include "stylefill/base/result.hpp"
#include "stylefill/motion/animation.hpp"

namespace stylefill::motion {

// `a` then `b`, overlapping by `crossfade` frames: a.frame_count + b.frame_count −
// crossfade frames. `b` is moved on the floor (the root's position channels on the two
// axes other than `up_axis`) so that it starts where a's overlap starts (with no
// overlap: one step of a's last velocity past a's end); its heading is kept, so a turn,
// if any, happens inside the overlap. In the overlap frame i (0-based) takes weight
// (i + 1)/(crossfade + 1) from b: a joint with three rotation channels of distinct axes
// is slerped, other channels are blended linearly (rotations after unwrapping to within
// 180° of a's). After the overlap b's rotations are written as the Euler triple nearest
// the previous frame (other rotation channels: shifted by whole turns), so there is no
// 360° or other-triple jump. Errors: other channel layouts, frame times that differ by
// more than 1e-9 relative, or a crossfade outside [0, min(frames) − 1].
Result<Animation> splice(const Animation& a, const Animation& b, int crossfade, int up_axis = 1);

// Frames [begin, end) of `a` (0 ≤ begin < end ≤ a.frame_count; asserted).
Animation slice_frames(const Animation& a, int begin, int end);

}  // namespace stylefill::motion
