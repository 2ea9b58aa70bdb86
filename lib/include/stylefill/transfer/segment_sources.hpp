#pragma once
// Change points by the style sources (method segmented, segment_by: sources): cut a
// target where its two parts would learn the style from different pairs of the style
// database, rather than where its pose changes (motion/segments.hpp). A part's pairs
// are weighted as core's blend weights a whole clip's: its skeletal power (Eq. 6)
// against each pair's neutral clip, through the blend kernel of width blend_width. The
// kernel is used whatever the selection: the nearest pair alone would make the score
// 0 or 1, and its best cut the first frame where the nearest pair flips. The weights
// are whole-body ones, also under blend_parts: limbs.

#include <span>
#include <vector>

#include "stylefill/transfer/style_db.hpp"

namespace stylefill::transfer {

// Skeletal power (Eq. 6) of any frame range of a target on a database's layout, from
// running sums: the RMS about the range's mean (without DC, by Parseval), or with
// include_dc the RMS. A layout DOF the target lacks reads as dof_signal gives it (zero,
// or its fixed value), as clip_power sees it. Sums are of x − x[0] per DOF, so a large
// constant angle does not cancel away the variance.
class PartPowers {
 public:
  PartPowers(const motion::Motion& target, const std::vector<motion::DofInfo>& layout, bool include_dc);
  // The power of frames [begin, end) per layout DOF into `out` (size of the layout).
  void power(int begin, int end, std::span<double> out) const;

 private:
  int frames_ = 0;
  bool include_dc_ = false;
  std::vector<double> s1_, s2_, offset_;  // [dof][frame + 1] running sums of x − x0; x0 per dof
};

// Starts of the segments after the first (motion::binary_segmentation). A cut's score
// is the total-variation distance ½·Σ_p |w_l(p) − w_r(p)| in [0, 1] between the
// normalised pair weights of the parts before and after it; a segment is cut while
// that is ≥ settings.segment_source_threshold, both parts last ≥ segments.min_seconds
// and there are at most segments.max_segments. Part powers come from running sums (the
// RMS about the part's mean, Eq. 6 without DC by Parseval; with power.include_dc, the
// RMS), so a scan costs O(frames · pairs · DOFs).
std::vector<int> source_change_points(const motion::Motion& target, const StyleDb& db, const TransferSettings& settings);

}  // namespace stylefill::transfer
