#pragma once
// Where a clip's content changes: the change points of a clip made of several actions
// (a walk that turns into a bow), for the segmented transfer (transfer/stylize.hpp).
// Binary segmentation under a piecewise-constant mean of two feature groups: the pose
// (every rotation DOF and the root's tilt, degrees) and the speed of each of those DOFs
// (|central difference|, smoothed over `speed_seconds`). A split at frame t explains,
// per group, the part of the sum of squared deviations from the means that the two
// parts' means remove, as a share of the whole clip's; its score is the mean of the
// groups' shares, so neither group's units matter. A segment is split at its best frame
// when the score is at least `threshold` and both parts last at least `min_seconds`;
// the best-scoring segment first.

#include <functional>
#include <span>
#include <vector>

#include "stylefill/motion/motion.hpp"

namespace stylefill::motion {

// threshold and min_seconds were chosen on the dev split (docs/DESIGN.md,
// segmented) among thresholds {0.1, 0.2, 0.3, 0.5} × shortest segments
// {0.5, 1} s and fixed grids of {0.5, 1, 2} s, by the smallest gain over core across
// the heterogeneous benchmark's two segments and the homogeneous family protocol, then
// the mean gain: 0.1 and 0.5 s scored +8.9 / 0 / 0 points (0.1 and 1 s: +5.3 / 0 / 0).
struct SegmentSettings {
  // Share, in [0, 1], of the whole clip's variance (about its means) a split must
  // explain, as the mean of the pose's and the speed's shares. 1 or more never splits.
  double threshold = 0.1;
  double min_seconds = 0.5;  // shortest segment, seconds (at least one frame)
  int max_segments = 8;      // at most this many segments (1: never split)
  // DOF speeds are averaged over a centred box of 2·round(speed_seconds / frame_time / 2)
  // + 1 frames (0.25 s: 9 frames, 0.3 s, at 30 fps).
  double speed_seconds = 0.25;
  bool use_speed = true;        // false: the pose group alone
  // > 0: no detection; cut every fixed_seconds (the last segment takes the remainder,
  // merged into the previous one when it is shorter than half a segment).
  double fixed_seconds = 0.0;
  bool operator==(const SegmentSettings&) const = default;
};

// The features change_points reads, [feature][frame], and each feature's group (0 pose,
// 1 speed).
struct SegmentFeatures {
  int frames = 0;
  int groups = 0;
  std::vector<std::vector<double>> rows;
  std::vector<int> group;
};
SegmentFeatures segment_features(const Motion& m, const SegmentSettings& settings);

// A split candidate: the frame the second part starts at and its score, the mean over
// the feature groups of the share of variance the split explains (best_split's
// `scale`); 0 when there is none.
struct SplitCandidate {
  int frame = -1;
  double explained = 0.0;
};

// Per group, the sum of squared deviations of frames [begin, end) from their means.
std::vector<double> group_sums(const SegmentFeatures& f, int begin, int end);

// The best split of frames [begin, end) with both parts at least `min_frames` long;
// frame −1 when the range is too short or no group varies in it. `explained` is a
// share of `scale` (per group sums, e.g. the whole clip's group_sums) or, when it is
// empty, of the range's own.
SplitCandidate best_split(const SegmentFeatures& f, int begin, int end, int min_frames, std::span<const double> scale = {});

// Starts of the segments after the first, ascending (empty: the clip is one segment).
// Deterministic: the segment whose best split explains most is split first, ties to
// the earliest frame.
std::vector<int> change_points(const Motion& m, const SegmentSettings& settings);

// The driver change_points runs, for any score: starting from one segment [0, frames),
// the segment whose best(begin, end) scores most is cut at its frame, while that score
// is ≥ threshold and there are fewer than max_segments; ties to the earliest segment.
// Returns the starts of the segments after the first, ascending.
std::vector<int> binary_segmentation(int frames, int max_segments, double threshold,
                                     const std::function<SplitCandidate(int, int)>& best);

// min_seconds in frames at `frame_time` (at least 1).
int min_segment_frames(const SegmentSettings& settings, double frame_time);

// Frames [begin, end) of `m` (0 ≤ begin < end ≤ m.frame_count; asserted): its DOFs,
// root path, heading and fixed channels; raw_first_frame is left as m's (it only seeds
// the Euler filter of compose()).
Motion slice_motion(const Motion& m, int begin, int end);

}  // namespace stylefill::motion
