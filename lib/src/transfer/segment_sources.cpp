#include "stylefill/transfer/segment_sources.hpp"

#include <algorithm>
#include <cmath>

#include "stylefill/motion/segments.hpp"
#include "stylefill/transfer/core.hpp"
#include "stylefill/transfer/style_delta.hpp"

namespace stylefill::transfer {

PartPowers::PartPowers(const motion::Motion& target, const std::vector<motion::DofInfo>& layout, bool include_dc)
    : frames_(target.frame_count), include_dc_(include_dc) {
  const int T = frames_, D = static_cast<int>(layout.size());
  s1_.assign(static_cast<std::size_t>(D) * (T + 1), 0.0);
  s2_.assign(s1_.size(), 0.0);
  offset_.assign(D, 0.0);
  std::vector<double> x(T);
  for (int d = 0; d < D; ++d) {
    if (!dof_signal(target, layout[d], x)) std::fill(x.begin(), x.end(), 0.0);
    const double x0 = T > 0 ? x[0] : 0.0;
    offset_[d] = x0;
    double* a = s1_.data() + static_cast<std::size_t>(d) * (T + 1);
    double* b = s2_.data() + static_cast<std::size_t>(d) * (T + 1);
    for (int t = 0; t < T; ++t) {
      const double y = x[t] - x0;
      a[t + 1] = a[t] + y;
      b[t + 1] = b[t] + y * y;
    }
  }
}

void PartPowers::power(int begin, int end, std::span<double> out) const {
  const double n = end - begin;
  for (std::size_t d = 0; d < out.size(); ++d) {
    const double* p1 = s1_.data() + d * (frames_ + 1);
    const double* p2 = s2_.data() + d * (frames_ + 1);
    const double mean = (p1[end] - p1[begin]) / n;  // of x − x0
    const double variance = std::max(0.0, (p2[end] - p2[begin]) / n - mean * mean);
    const double full_mean = mean + offset_[d];
    out[d] = std::sqrt(include_dc_ ? variance + full_mean * full_mean : variance);
  }
}

std::vector<int> source_change_points(const motion::Motion& target, const StyleDb& db, const TransferSettings& settings) {
  const motion::SegmentSettings& seg = settings.segments;
  const int T = target.frame_count, P = static_cast<int>(db.pairs().size());
  if (seg.max_segments <= 1 || T < 2 || P < 2 || settings.segment_source_threshold > 1) return {};
  const auto& layout = db.layout();
  const int D = static_cast<int>(layout.size());
  const PartPowers parts(target, layout, settings.power.include_dc);
  std::vector<double> power(D), distance(P), wl(P), wr(P);
  // The normalised pair weights of frames [a, b) into w.
  auto weights = [&](int a, int b, std::vector<double>& w) {
    parts.power(a, b, power);
    for (int p = 0; p < P; ++p) {
      const Eigen::VectorXd& pn = db.clip_power_of(db.pairs()[p].neutral);
      double d2 = 0;
      for (int d = 0; d < D; ++d) d2 += (pn[d] - power[d]) * (pn[d] - power[d]);
      distance[p] = std::sqrt(d2);
    }
    w = blend_weights(distance, settings.blend_width);
    double sum = 0;
    for (double v : w) sum += v;
    for (double& v : w) v /= sum;
  };
  const int min_frames = motion::min_segment_frames(seg, target.frame_time);
  auto best = [&](int begin, int end) {
    motion::SplitCandidate c;
    for (int t = begin + min_frames; t + min_frames <= end; ++t) {
      weights(begin, t, wl);
      weights(t, end, wr);
      double tv = 0;
      for (int p = 0; p < P; ++p) tv += std::abs(wl[p] - wr[p]);
      tv *= 0.5;
      if (tv > c.explained) c = {t, tv};
    }
    return c;
  };
  return motion::binary_segmentation(T, seg.max_segments, settings.segment_source_threshold, best);
}

}  // namespace stylefill::transfer
