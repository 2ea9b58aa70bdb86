#include "stylefill/transfer/grouped_blend.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <map>
#include <numeric>
#include <optional>

#include "stylefill/spectral/spectrum.hpp"
#include "stylefill/base/dmath.hpp"

namespace stylefill::transfer {

PairGroups group_pairs(std::span<const ClipSpectrum* const> clips, std::span<const std::array<int, 2>> pairs,
                       std::span<const StyleDelta> posture, bool ratios) {
  assert(posture.size() == pairs.size());
  return group_pairs(
      clips, pairs, [&](std::size_t p, StyleDelta&) -> const StyleDelta& { return posture[p]; }, ratios);
}

PairGroups group_pairs(std::span<const ClipSpectrum* const> clips, std::span<const std::array<int, 2>> pairs,
                       const PostureOf& posture, bool ratios) {
  assert(!pairs.empty());
  PairGroups g;
  g.ratios = ratios;
  const int D = static_cast<int>(clips[pairs.front()[1]]->present.size());
  g.dofs = D;
  std::vector<int> group_of_clip(clips.size(), -1);
  for (const auto& [s, n] : pairs)
    if (group_of_clip[n] < 0) {
      group_of_clip[n] = static_cast<int>(g.neutral.size());
      g.neutral.push_back(n);
    }
  const std::size_t G = g.neutral.size();
  g.pairs_in.assign(G, 0);
  g.count.assign(G * D, 0.0);
  g.log_ratio.assign(ratios ? G * D : 0, 0.0);
  g.dir.assign(G * D, 0.0);
  g.length.assign(G, 0.0);
  g.length_count.assign(G, 0.0);
  g.present.assign(D, 0);
  std::map<int, std::vector<int>> partners;  // styled clip -> its groups
  std::vector<std::vector<std::size_t>> members(G);  // group -> its pairs, in pair order
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const auto& [s, n] = pairs[p];
    const int k = group_of_clip[n];
    g.group_of_pair.push_back(k);
    ++g.pairs_in[k];
    partners[s].push_back(k);
    members[k].push_back(p);
  }
  // Each group's sums over its pairs, in pair order; the DOFs some pair has, per group.
  std::vector<char> present(G * D, 0);
#pragma omp parallel
  {
    StyleDelta scratch;
#pragma omp for schedule(dynamic)
    for (std::size_t k = 0; k < G; ++k)
      for (const std::size_t p : members[k]) {
        const StyleDelta& x = posture(p, scratch);
        const double norm = posture_norm(x);
        if (norm > 0) {
          g.length[k] += norm;
          g.length_count[k] += 1;
        }
        for (int d = 0; d < D; ++d) {
          if (!x.present[d]) continue;
          // The blend's ΔR coefficients read the clips' presence (blend_groups): a pair has
          // a DOF when both its clips do, as pair_delta makes it.
          assert(clips[pairs[p][0]]->present[d] && clips[pairs[p][1]]->present[d]);
          present[k * D + d] = 1;
          const std::size_t at = k * D + d;
          g.count[at] += 1;
          if (ratios) g.log_ratio[at] += dmath::log(x.ratio[d]);
          if (norm > 0) g.dir[at] += x.dmu[d] / norm;
        }
      }
  }
  for (std::size_t k = 0; k < G; ++k)
    for (int d = 0; d < D; ++d) g.present[d] |= present[k * D + d];
  std::map<std::vector<int>, int> set_index;
  for (auto& [s, ks] : partners) {
    std::sort(ks.begin(), ks.end());
    const auto [it, fresh] = set_index.try_emplace(ks, static_cast<int>(g.sets.size()));
    if (fresh) g.sets.push_back(ks);
    g.styled.push_back(s);
    g.set_of_styled.push_back(it->second);
  }
  auto length_of = [&](int clip) { return clips[static_cast<std::size_t>(clip)]->n; };
  g.by_length.resize(G);
  std::iota(g.by_length.begin(), g.by_length.end(), 0);
  std::stable_sort(g.by_length.begin(), g.by_length.end(),
                   [&](int a, int b) { return length_of(g.neutral[a]) < length_of(g.neutral[b]); });
  for (std::size_t i = 0; i < G; ++i)
    if (i == 0 || length_of(g.neutral[g.by_length[i]]) != length_of(g.neutral[g.by_length[i - 1]]))
      g.length_starts.push_back(static_cast<int>(i));
  g.length_starts.push_back(static_cast<int>(G));
  g.set_styled.resize(g.sets.size());
  for (std::size_t i = 0; i < g.styled.size(); ++i) g.set_styled[g.set_of_styled[i]].push_back(g.styled[i]);
  for (auto& members : g.set_styled)
    std::stable_sort(members.begin(), members.end(), [&](int a, int b) { return length_of(a) < length_of(b); });
  return g;
}

namespace {

// For every target t: dR_t (on its n_t-frame bins, [dof][bin]) += Σ_i coef(t, i, d) ·
// A_i,d resampled, over `members` (clips of one length, in order). The clips are summed
// on their own bins and each sum resampled once; a lone clip is resampled with its
// coefficient. The clips are read once for all targets, and each target's numbers are
// the same bits as with it alone (its sums are made in the same order).
template <class Coef, class Frames, class Out>
void accumulate_one_length(std::span<const ClipSpectrum* const> clips, std::span<const int> members, std::size_t targets,
                           const Coef& coef, const Frames& frames, const Out& dR, std::vector<double>& scratch) {
  const ClipSpectrum& first = *clips[static_cast<std::size_t>(members.front())];
  const int D = static_cast<int>(first.present.size()), src_bins = first.bins;
  if (members.size() == 1) {
    for (std::size_t t = 0; t < targets; ++t) {
      std::optional<spectral::BinResampler> onto;  // made for the first DOF that needs it
      const int n = frames(t), bins = spectral::bin_count(n);
      for (int d = 0; d < D; ++d) {
        const double c = coef(t, std::size_t{0}, d);
        if (c == 0.0) continue;
        if (!onto) onto.emplace(first.n, n);
        onto->accumulate(first.amplitudes(d), c,
                         dR(t).subspan(static_cast<std::size_t>(d) * bins, static_cast<std::size_t>(bins)));
      }
    }
    return;
  }
  const std::size_t per = static_cast<std::size_t>(D) * src_bins;
  scratch.assign(targets * per, 0.0);
  std::vector<char> any(targets * D, 0);
  for (std::size_t i = 0; i < members.size(); ++i) {
    const ClipSpectrum& clip = *clips[static_cast<std::size_t>(members[i])];
    assert(clip.n == first.n);
    for (std::size_t t = 0; t < targets; ++t)
      for (int d = 0; d < D; ++d) {
        const double c = coef(t, i, d);
        if (c == 0.0) continue;
        any[t * D + d] = 1;
        const double* a = clip.amplitudes(d).data();
        double* sum = scratch.data() + t * per + static_cast<std::size_t>(d) * src_bins;
        for (int b = 0; b < src_bins; ++b) sum[b] += c * a[b];
      }
  }
  for (std::size_t t = 0; t < targets; ++t) {
    std::optional<spectral::BinResampler> onto;
    const int n = frames(t), bins = spectral::bin_count(n);
    for (int d = 0; d < D; ++d) {
      if (!any[t * D + d]) continue;
      if (!onto) onto.emplace(first.n, n);
      onto->accumulate(std::span<const double>(scratch.data() + t * per + static_cast<std::size_t>(d) * src_bins, src_bins),
                       1.0, dR(t).subspan(static_cast<std::size_t>(d) * bins, static_cast<std::size_t>(bins)));
    }
  }
}

}  // namespace

std::shared_ptr<const std::vector<double>> StyledSums::at(std::span<const ClipSpectrum* const> clips,
                                                          const PairGroups& groups, int n) {
  const std::size_t per_set = static_cast<std::size_t>(groups.dofs) * spectral::bin_count(n);
  const std::size_t bytes = groups.set_styled.size() * per_set * sizeof(double);
  std::shared_ptr<Entry> entry;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    assert(!first_clip_ || first_clip_ == clips.front());  // the sums are of one set of clips
    first_clip_ = clips.front();
    if (const auto it = by_length_.find(n); it != by_length_.end()) {
      entry = it->second;
    } else if ((!seen_.insert(n).second || groups.styled.size() >= kKeepAtOnce * groups.set_styled.size()) &&
               bytes <= kMaxBytes) {
      if (bytes_ + bytes > kMaxBytes) {  // entries being read stay alive with their readers
        by_length_.clear();
        bytes_ = 0;
      }
      entry = by_length_[n] = std::make_shared<Entry>();
      bytes_ += bytes;
    }
  }
  if (!entry) entry = std::make_shared<Entry>();  // a length asked for once so far: not kept
  std::call_once(entry->made, [&] {
    entry->sums.assign(groups.set_styled.size() * per_set, 0.0);
    std::vector<double> scratch;
    for (std::size_t s = 0; s < groups.set_styled.size(); ++s) {
      const std::vector<int>& members = groups.set_styled[s];  // by length
      const std::span<double> sum(entry->sums.data() + s * per_set, per_set);
      for (std::size_t i0 = 0; i0 < members.size();) {
        std::size_t i1 = i0 + 1;
        while (i1 < members.size() && clips[members[i1]]->n == clips[members[i0]]->n) ++i1;
        accumulate_one_length(
            clips, std::span<const int>(members).subspan(i0, i1 - i0), 1,
            [&](std::size_t, std::size_t i, int d) { return clips[members[i0 + i]]->present[d] ? 1.0 : 0.0; },
            [&](std::size_t) { return n; }, [&](std::size_t) { return sum; }, scratch);
        i0 = i1;
      }
    }
  });
  return {entry, &entry->sums};  // aliasing: the entry owns the sums
}

void group_weights(std::span<const double> distance, std::span<const int> multiplicity, double width,
                   std::span<double> w) {
  assert(distance.size() == multiplicity.size() && w.size() == distance.size());
  const std::size_t G = distance.size();
  std::fill(w.begin(), w.end(), 1.0);
  if (G == 0) return;
  // The median of the pairs' distances: the group distances sorted, each counted as
  // often as it has pairs (blend_weights' sorted list, without making it).
  std::vector<std::size_t> order(G);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return distance[a] < distance[b]; });
  const std::size_t m = std::accumulate(multiplicity.begin(), multiplicity.end(), std::size_t{0});
  auto at_rank = [&](std::size_t r) {  // the r-th (from 0) of the sorted pair distances
    std::size_t seen = 0;
    for (std::size_t i : order) {
      seen += static_cast<std::size_t>(multiplicity[i]);
      if (r < seen) return distance[i];
    }
    return distance[order.back()];
  };
  const double median = m % 2 ? at_rank(m / 2) : 0.5 * (at_rank(m / 2 - 1) + at_rank(m / 2));
  const double nearest = distance[order.front()];
  const double sigma = width * median;
  if (!(sigma > 0)) {
    for (std::size_t k = 0; k < G; ++k) w[k] = distance[k] == nearest ? 1.0 : 0.0;
    return;
  }
  for (std::size_t k = 0; k < G; ++k) w[k] = dmath::exp(-distance[k] * distance[k] / (2 * sigma * sigma));
  if (*std::max_element(w.begin(), w.end()) == 0.0)
    for (std::size_t k = 0; k < G; ++k)
      w[k] = dmath::exp(-(distance[k] - nearest) * (distance[k] + nearest) / (2 * sigma * sigma));
}

void group_shares(const PairGroups& groups, std::span<const double> weights, std::span<double> share) {
  assert(weights.size() == groups.neutral.size());
  double total = 0;
  for (std::size_t k = 0; k < weights.size(); ++k) total += weights[k] * groups.pairs_in[k];
  for (std::size_t k = 0; k < weights.size(); ++k) share[groups.neutral[k]] += weights[k] * groups.pairs_in[k] / total;
  std::vector<double> set_share(groups.sets.size(), 0.0);
  for (std::size_t s = 0; s < groups.sets.size(); ++s)
    for (int k : groups.sets[s]) set_share[s] += weights[static_cast<std::size_t>(k)];
  for (std::size_t i = 0; i < groups.styled.size(); ++i)
    share[groups.styled[i]] += set_share[static_cast<std::size_t>(groups.set_of_styled[i])] / total;
}

namespace {

// blend_groups' posture and amplitude ratio (as blend_deltas over the pairs: each
// group's pairs share its weight) into `out`, and Σ_p w_p per DOF into `wsum`.
void blend_posture(const PairGroups& groups, std::span<const double> weights, StyleDelta& out, std::vector<double>& wsum) {
  const int D = groups.dofs;
  const std::size_t G = groups.neutral.size();
  out.present = groups.present;
  out.dmu.assign(D, 0.0);
  out.ratio.assign(D, 1.0);
  wsum.assign(D, 0.0);
  std::vector<double> log_ratio(D, 0.0), dir(D, 0.0);
  double length = 0.0, length_w = 0.0;
  for (std::size_t k = 0; k < G; ++k) {
    length += weights[k] * groups.length[k];
    length_w += weights[k] * groups.length_count[k];
    const double *count = groups.count.data() + k * D, *dr = groups.dir.data() + k * D;
    const double w = weights[k];
    for (int d = 0; d < D; ++d) {
      wsum[d] += w * count[d];
      dir[d] += w * dr[d];
    }
    if (groups.ratios)
      for (int d = 0; d < D; ++d) log_ratio[d] += w * groups.log_ratio[k * D + d];
  }
  double dir_norm2 = 0.0, scale = 0.0;
  for (int d = 0; d < D; ++d) dir_norm2 += dir[d] * dir[d];
  if (dir_norm2 > 0 && length_w > 0) scale = (length / length_w) / std::sqrt(dir_norm2);
  for (int d = 0; d < D; ++d) {
    if (!out.present[d] || !(wsum[d] > 0)) continue;
    if (groups.ratios) out.ratio[d] = dmath::exp(log_ratio[d] / wsum[d]);
    out.dmu[d] = dir[d] * scale;
  }
}

// The styled side of ΔR: a styled clip's coefficient is the weight of its set's groups
// whose neutral clip has the DOF (when it has it itself), so each set's clips are
// summed once per target length (StyledSums) and scaled here.
void add_styled(std::span<const ClipSpectrum* const> clips, const PairGroups& groups, std::span<const double> weights,
                StyleDelta& out, int n) {
  const int D = groups.dofs, bins = out.bins;
  std::vector<double> set_weight(groups.sets.size() * static_cast<std::size_t>(D), 0.0);
  for (std::size_t s = 0; s < groups.sets.size(); ++s)
    for (int k : groups.sets[s]) {
      const ClipSpectrum& neutral = *clips[groups.neutral[k]];
      for (int d = 0; d < D; ++d)
        if (neutral.present[d]) set_weight[s * D + d] += weights[static_cast<std::size_t>(k)];
    }
  const std::shared_ptr<const std::vector<double>> styled = groups.styled_sums.at(clips, groups, n);
  for (std::size_t s = 0; s < groups.sets.size(); ++s)
    for (int d = 0; d < D; ++d) {
      const double c = set_weight[s * D + d];
      if (c == 0.0) continue;
      const double* sum = styled->data() + (s * D + d) * bins;
      double* dR = out.dR.data() + static_cast<std::size_t>(d) * bins;
      for (int b = 0; b < bins; ++b) dR[b] += c * sum[b];
    }
}

}  // namespace

std::vector<StyleDelta> blend_groups(std::span<const ClipSpectrum* const> clips, const PairGroups& groups,
                                     std::span<const std::span<const double>> weights, std::span<const int> frames) {
  const int D = groups.dofs;
  const std::size_t T = frames.size();
  assert(weights.size() == T && !groups.length_starts.empty());  // groups made by group_pairs
  std::vector<StyleDelta> out(T);
  std::vector<std::vector<double>> wsum(T);
  for (std::size_t t = 0; t < T; ++t) {
    assert(weights[t].size() == groups.neutral.size());
    out[t].bins = spectral::bin_count(frames[t]);
    out[t].dR.assign(static_cast<std::size_t>(D) * out[t].bins, 0.0);
    blend_posture(groups, weights[t], out[t], wsum[t]);
  }
  // ΔR = Σ_p w_p (S_p − R_p) / Σ_p w_p per DOF. The neutral side, per clip length: a
  // neutral clip's coefficient is minus its weight times its pairs with the DOF.
  std::vector<double> scratch;
  std::vector<int> members;
  for (std::size_t l = 0; l + 1 < groups.length_starts.size(); ++l) {
    const std::span<const int> in_length(groups.by_length.data() + groups.length_starts[l],
                                         static_cast<std::size_t>(groups.length_starts[l + 1] - groups.length_starts[l]));
    members.clear();
    for (int k : in_length) members.push_back(groups.neutral[k]);
    accumulate_one_length(
        clips, members, T,
        [&](std::size_t t, std::size_t i, int d) {
          const std::size_t k = static_cast<std::size_t>(in_length[i]);
          return -weights[t][k] * groups.count[k * D + d];
        },
        [&](std::size_t t) { return frames[t]; }, [&](std::size_t t) { return std::span<double>(out[t].dR); }, scratch);
  }
  for (std::size_t t = 0; t < T; ++t) {
    add_styled(clips, groups, weights[t], out[t], frames[t]);
    normalize_dR(out[t], wsum[t]);
  }
  return out;
}

StyleDelta blend_groups(std::span<const ClipSpectrum* const> clips, const PairGroups& groups,
                        std::span<const double> weights, const motion::Motion& target) {
  assert(target.dof_count() == groups.dofs);
  const std::span<const double> w[] = {weights};
  const int frames[] = {target.frame_count};
  return std::move(blend_groups(clips, groups, w, frames).front());
}

}  // namespace stylefill::transfer
