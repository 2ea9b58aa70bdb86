#include "stylefill/transfer/grouped_blend.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <map>
#include <numeric>

#include "stylefill/spectral/spectrum.hpp"
#include "stylefill/base/dmath.hpp"

namespace stylefill::transfer {

PairGroups group_pairs(std::span<const ClipSpectrum* const> clips, std::span<const std::array<int, 2>> pairs,
                       std::span<const StyleDelta> posture) {
  assert(posture.size() == pairs.size());
  return group_pairs(clips, pairs, [&](std::size_t p, StyleDelta&) -> const StyleDelta& { return posture[p]; });
}

PairGroups group_pairs(std::span<const ClipSpectrum* const> clips, std::span<const std::array<int, 2>> pairs,
                       const PostureOf& posture) {
  assert(!pairs.empty());
  PairGroups g;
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
  g.log_ratio.assign(G * D, 0.0);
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
          g.log_ratio[at] += dmath::log(x.ratio[d]);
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
  return g;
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

StyleDelta blend_groups(std::span<const ClipSpectrum* const> clips, const PairGroups& groups,
                        std::span<const double> weights, const motion::Motion& target) {
  const int D = groups.dofs, n = target.frame_count, bins = spectral::bin_count(n);
  const std::size_t G = groups.neutral.size();
  assert(target.dof_count() == D && weights.size() == G);
  StyleDelta out;
  out.bins = bins;
  out.present = groups.present;
  out.dR.assign(static_cast<std::size_t>(D) * bins, 0.0);
  out.dmu.assign(D, 0.0);
  out.ratio.assign(D, 1.0);
  // The posture and ratio, as blend_deltas over the pairs (each group's pairs share its weight).
  std::vector<double> wsum(D, 0.0), log_ratio(D, 0.0), dir(D, 0.0);
  double length = 0.0, length_w = 0.0;
  for (std::size_t k = 0; k < G; ++k) {
    length += weights[k] * groups.length[k];
    length_w += weights[k] * groups.length_count[k];
    const double *count = groups.count.data() + k * D, *lr = groups.log_ratio.data() + k * D,
                 *dr = groups.dir.data() + k * D;
    for (int d = 0; d < D; ++d) {
      const double w = weights[k];
      wsum[d] += w * count[d];
      log_ratio[d] += w * lr[d];
      dir[d] += w * dr[d];
    }
  }
  double dir_norm2 = 0.0, scale = 0.0;
  for (int d = 0; d < D; ++d) dir_norm2 += dir[d] * dir[d];
  if (dir_norm2 > 0 && length_w > 0) scale = (length / length_w) / std::sqrt(dir_norm2);
  for (int d = 0; d < D; ++d) {
    if (!out.present[d] || !(wsum[d] > 0)) continue;
    out.ratio[d] = dmath::exp(log_ratio[d] / wsum[d]);
    out.dmu[d] = dir[d] * scale;
  }
  // ΔR = Σ_p w_p (S_p − R_p) / Σ_p w_p per DOF, per clip: a neutral clip's coefficient is
  // minus its weight times its pairs with the DOF; a styled clip's, the weights of its
  // groups whose neutral clip has the DOF (when it has it itself).
  std::vector<double> coef(D);
  for (std::size_t k = 0; k < G; ++k) {
    for (int d = 0; d < D; ++d) coef[d] = -weights[k] * groups.count[k * D + d];
    accumulate_amplitudes(*clips[groups.neutral[k]], coef, n, out);
  }
  std::vector<double> set_weight(groups.sets.size() * static_cast<std::size_t>(D), 0.0);
  for (std::size_t s = 0; s < groups.sets.size(); ++s)
    for (int k : groups.sets[s]) {
      const ClipSpectrum& neutral = *clips[groups.neutral[k]];
      for (int d = 0; d < D; ++d)
        if (neutral.present[d]) set_weight[s * D + d] += weights[static_cast<std::size_t>(k)];
    }
  for (std::size_t i = 0; i < groups.styled.size(); ++i) {
    const ClipSpectrum& styled = *clips[groups.styled[i]];
    const double* sw = set_weight.data() + static_cast<std::size_t>(groups.set_of_styled[i]) * D;
    for (int d = 0; d < D; ++d) coef[d] = styled.present[d] ? sw[d] : 0.0;
    accumulate_amplitudes(styled, coef, n, out);
  }
  normalize_dR(out, wsum);
  return out;
}

}  // namespace stylefill::transfer
