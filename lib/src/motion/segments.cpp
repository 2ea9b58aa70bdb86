#include "stylefill/motion/segments.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace stylefill::motion {

namespace {

bool is_pose(DofKind k) { return k == DofKind::rotation || k == DofKind::rotation_log || k == DofKind::root_tilt; }

}  // namespace

SegmentFeatures segment_features(const Motion& m, const SegmentSettings& settings) {
  SegmentFeatures f;
  f.frames = m.frame_count;
  const int T = m.frame_count;
  for (int d = 0; d < m.dof_count(); ++d)
    if (is_pose(m.dofs[d].kind)) {
      const auto x = m.dof(d);
      f.rows.emplace_back(x.begin(), x.end());
      f.group.push_back(0);
    }
  f.groups = f.rows.empty() ? 0 : 1;
  if (!settings.use_speed || T < 2 || f.rows.empty()) return f;
  // Speeds, degrees per second, then a centred running mean over the box (shrunk at
  // the clip's ends).
  const int half = std::max(0, static_cast<int>(std::lround(settings.speed_seconds / m.frame_time / 2)));
  const std::size_t P = f.rows.size();
  std::vector<double> v(T), prefix(T + 1);
  for (std::size_t i = 0; i < P; ++i) {
    const std::vector<double>& x = f.rows[i];
    for (int t = 0; t < T; ++t) {
      const int a = std::max(0, t - 1), b = std::min(T - 1, t + 1);
      v[t] = std::abs(x[b] - x[a]) / ((b - a) * m.frame_time);
    }
    for (int t = 0; t < T; ++t) prefix[t + 1] = prefix[t] + v[t];
    std::vector<double> row(T);
    for (int t = 0; t < T; ++t) {
      const int a = std::max(0, t - half), b = std::min(T, t + half + 1);
      row[t] = (prefix[b] - prefix[a]) / (b - a);
    }
    f.rows.push_back(std::move(row));
    f.group.push_back(1);
  }
  f.groups = 2;
  return f;
}

namespace {

// Per feature, the mean of frames [begin, end) into `mean`; per group, the sum of squared
// deviations from those means into `total` (both resized; begin < end).
void centred_sums(const SegmentFeatures& f, int begin, int end, std::vector<double>& mean, std::vector<double>& total) {
  const int n = end - begin;
  mean.assign(f.rows.size(), 0.0);
  total.assign(f.groups, 0.0);
  for (std::size_t i = 0; i < f.rows.size(); ++i) {
    const std::vector<double>& x = f.rows[i];
    for (int t = begin; t < end; ++t) mean[i] += x[t];
    mean[i] /= n;
    for (int t = begin; t < end; ++t) total[f.group[i]] += (x[t] - mean[i]) * (x[t] - mean[i]);
  }
}

}  // namespace

std::vector<double> group_sums(const SegmentFeatures& f, int begin, int end) {
  std::vector<double> mean, total(f.groups, 0.0);
  if (end > begin) centred_sums(f, begin, end, mean, total);
  return total;
}

SplitCandidate best_split(const SegmentFeatures& f, int begin, int end, int min_frames, std::span<const double> scale) {
  assert(0 <= begin && begin <= end && end <= f.frames);
  assert(scale.empty() || static_cast<int>(scale.size()) == f.groups);
  min_frames = std::max(1, min_frames);
  SplitCandidate best;
  const int n = end - begin;
  if (n < 2 * min_frames || f.groups == 0) return best;
  // Per group, the sum of squares about the range's mean, and for each split the part
  // the two means explain: with S_l the left part's sum of centred values,
  // n_l·n_r/n·|m_l − m_r|² = |S_l|²·n/(n_l·n_r). Centring first avoids cancellation.
  const std::size_t F = f.rows.size();
  std::vector<double> mean, total, left(F, 0.0), s2(f.groups);
  centred_sums(f, begin, end, mean, total);
  // The shares are of `scale` (the whole clip's sums) when given, else of this range's.
  // The score is their mean over the groups that vary in the denominator: a group
  // constant over this range (held frames) then counts as explaining nothing, instead
  // of leaving the other group's share undiluted.
  std::vector<double> denom = scale.empty() ? total : std::vector<double>(scale.begin(), scale.end());
  int groups = 0, varying = 0;
  for (int g = 0; g < f.groups; ++g) {
    groups += denom[g] > 0;
    varying += total[g] > 0 && denom[g] > 0;
  }
  if (varying == 0) return best;
  for (int t = begin + 1; t < end; ++t) {
    std::fill(s2.begin(), s2.end(), 0.0);
    for (std::size_t i = 0; i < F; ++i) {
      left[i] += f.rows[i][t - 1] - mean[i];
      s2[f.group[i]] += left[i] * left[i];
    }
    const int nl = t - begin, nr = end - t;
    if (nl < min_frames || nr < min_frames) continue;
    double score = 0;
    for (int g = 0; g < f.groups; ++g)
      if (total[g] > 0 && denom[g] > 0) score += s2[g] * n / (static_cast<double>(nl) * nr) / denom[g];
    score /= groups;
    if (score > best.explained) best = {t, score};
  }
  return best;
}

std::vector<int> change_points(const Motion& m, const SegmentSettings& settings) {
  if (settings.max_segments <= 1 || m.frame_count < 2) return {};
  if (settings.fixed_seconds > 0) {
    const int len = std::max(1, static_cast<int>(std::lround(settings.fixed_seconds / m.frame_time)));
    std::vector<int> cuts;
    for (int t = len; 2 * (m.frame_count - t) >= len && static_cast<int>(cuts.size()) + 1 < settings.max_segments; t += len)
      cuts.push_back(t);
    return cuts;
  }
  if (settings.threshold >= 1) return {};
  const int min_frames = min_segment_frames(settings, m.frame_time);
  const SegmentFeatures f = segment_features(m, settings);
  // Every split is scored against the whole clip's variance, so a part of a part must
  // explain as much of the clip as the first cut did: recursion stops by itself.
  const std::vector<double> whole = group_sums(f, 0, m.frame_count);
  return binary_segmentation(m.frame_count, settings.max_segments, settings.threshold,
                             [&](int begin, int end) { return best_split(f, begin, end, min_frames, whole); });
}

std::vector<int> binary_segmentation(int frames, int max_segments, double threshold,
                                     const std::function<SplitCandidate(int, int)>& best) {
  std::vector<int> starts{0};
  std::vector<SplitCandidate> candidate{best(0, frames)};  // per segment
  while (static_cast<int>(starts.size()) < max_segments) {
    std::size_t pick = candidate.size();
    for (std::size_t s = 0; s < candidate.size(); ++s)
      if (candidate[s].frame >= 0 && candidate[s].explained >= threshold &&
          (pick == candidate.size() || candidate[s].explained > candidate[pick].explained))
        pick = s;
    if (pick == candidate.size()) break;
    const int t = candidate[pick].frame;
    const int end = pick + 1 < starts.size() ? starts[pick + 1] : frames;
    starts.insert(starts.begin() + static_cast<std::ptrdiff_t>(pick) + 1, t);
    candidate[pick] = best(starts[pick], t);
    candidate.insert(candidate.begin() + static_cast<std::ptrdiff_t>(pick) + 1, best(t, end));
  }
  return {starts.begin() + 1, starts.end()};
}

int min_segment_frames(const SegmentSettings& settings, double frame_time) {
  return std::max(1, static_cast<int>(std::ceil(settings.min_seconds / frame_time - 1e-9)));
}

Motion slice_motion(const Motion& m, int begin, int end) {
  assert(0 <= begin && begin < end && end <= m.frame_count);
  Motion out = m;
  out.frame_count = end - begin;
  auto cut = [&](const std::vector<double>& v, std::size_t rows) {
    std::vector<double> r(rows * out.frame_count);
    for (std::size_t k = 0; k < rows; ++k)
      std::copy_n(v.begin() + static_cast<std::ptrdiff_t>(k * m.frame_count + begin), out.frame_count,
                  r.begin() + static_cast<std::ptrdiff_t>(k * out.frame_count));
    return r;
  };
  out.values = cut(m.values, m.dofs.size());
  out.fixed_channels.clear();
  out.fixed_values.clear();
  out.fixed_begin = {0};
  std::vector<double> frames(out.frame_count);
  for (std::size_t k = 0; k < m.fixed_channels.size(); ++k) {
    for (int f = 0; f < out.frame_count; ++f) frames[f] = m.fixed_value(k, begin + f);
    out.add_fixed(m.fixed_channels[k], frames);
  }
  for (std::vector<double>* path : {&out.path_a, &out.path_b, &out.heading})
    if (!path->empty()) *path = std::vector<double>(path->begin() + begin, path->begin() + end);
  return out;
}

}  // namespace stylefill::motion
