#include "stylefill/transfer/segment_sources.hpp"

#include <algorithm>
#include <cmath>

#include "stylefill/motion/segments.hpp"
#include "stylefill/transfer/core.hpp"
#include "stylefill/transfer/style_delta.hpp"

namespace stylefill::transfer {

std::vector<int> source_change_points(const motion::Motion& target, const StyleDb& db, const TransferSettings& settings) {
  const motion::SegmentSettings& seg = settings.segments;
  const int T = target.frame_count, P = static_cast<int>(db.pairs().size());
  if (seg.max_segments <= 1 || T < 2 || P < 2 || settings.segment_source_threshold > 1) return {};
  const auto& layout = db.layout();
  const int D = static_cast<int>(layout.size());
  // Running sums of every layout DOF's signal (dof_signal: a DOF the target lacks is
  // zero, or its fixed value, as clip_power sees it).
  std::vector<double> s1(static_cast<std::size_t>(D) * (T + 1), 0.0), s2(s1.size(), 0.0), x(T);
  for (int d = 0; d < D; ++d) {
    if (!dof_signal(target, layout[d], x)) std::fill(x.begin(), x.end(), 0.0);
    double* a = s1.data() + static_cast<std::size_t>(d) * (T + 1);
    double* b = s2.data() + static_cast<std::size_t>(d) * (T + 1);
    for (int t = 0; t < T; ++t) {
      a[t + 1] = a[t] + x[t];
      b[t + 1] = b[t] + x[t] * x[t];
    }
  }
  std::vector<double> power(D), distance(P), wl(P), wr(P);
  // The normalised pair weights of frames [a, b) into w.
  auto weights = [&](int a, int b, std::vector<double>& w) {
    const double n = b - a;
    for (int d = 0; d < D; ++d) {
      const double* p1 = s1.data() + static_cast<std::size_t>(d) * (T + 1);
      const double* p2 = s2.data() + static_cast<std::size_t>(d) * (T + 1);
      const double mean = (p1[b] - p1[a]) / n, square = (p2[b] - p2[a]) / n;
      power[d] = std::sqrt(std::max(0.0, settings.power.include_dc ? square : square - mean * mean));
    }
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
