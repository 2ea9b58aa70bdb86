#include "stylefill/transfer/style_delta.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <optional>

#include "stylefill/motion/euler.hpp"
#include "stylefill/spectral/power.hpp"
#include "stylefill/spectral/spectrum.hpp"
#include "stylefill/base/dmath.hpp"

namespace stylefill::transfer {

namespace {
constexpr double kMaxRatio = 4.0;
}

std::vector<double> dof_powers(const ClipSpectrum& cs) {
  std::vector<double> p(cs.present.size(), 0.0);
  for (std::size_t d = 0; d < p.size(); ++d)
    if (cs.present[d]) p[d] = spectral::drms_power(cs.amplitudes(static_cast<int>(d)), cs.n);
  return p;
}

void pair_posture(const ClipSpectrum& source, std::span<const double> ps, const ClipSpectrum& reference,
                  std::span<const double> pr, const std::vector<motion::DofInfo>& dofs, double ratio_prior, bool ratios,
                  StyleDelta& out) {
  const int D = static_cast<int>(dofs.size());
  out.bins = 0;
  out.dR.clear();
  out.present.assign(D, 0);
  out.dmu.assign(D, 0.0);
  out.ratio.assign(D, 1.0);
  double prior = 0;
  if (ratios && ratio_prior > 0) {
    std::vector<double> moving;
    for (int d = 0; d < D; ++d)
      if (source.present[d] && reference.present[d] && pr[d] > 1e-12) moving.push_back(pr[d]);
    if (!moving.empty()) {
      std::nth_element(moving.begin(), moving.begin() + moving.size() / 2, moving.end());
      prior = ratio_prior * moving[moving.size() / 2];
    }
  }
  for (int d = 0; d < D; ++d) {
    if (!source.present[d] || !reference.present[d]) continue;
    out.present[d] = 1;
    out.dmu[d] = dofs[d].kind == motion::DofKind::rotation ? motion::unwrap_near(source.mean[d] - reference.mean[d], 0.0)
                                                           : source.mean[d] - reference.mean[d];
    if (ratios && pr[d] > 1e-12 && ps[d] > 1e-12)
      out.ratio[d] = std::clamp((ps[d] + prior) / (pr[d] + prior), 1.0 / kMaxRatio, kMaxRatio);
  }
}

StyleDelta pair_delta(const ClipSpectrum& source, std::span<const double> ps, const ClipSpectrum& reference,
                      std::span<const double> pr, const motion::Motion& target, double ratio_prior, bool with_dR) {
  StyleDelta out;
  pair_posture(source, ps, reference, pr, target.dofs, ratio_prior, true, out);
  if (!with_dR) return out;
  const int D = target.dof_count(), n = target.frame_count;
  out.bins = spectral::bin_count(n);
  out.dR.assign(static_cast<std::size_t>(D) * out.bins, 0.0);
  std::vector<double> s(out.bins), r(out.bins);
  for (int d = 0; d < D; ++d) {
    if (!out.present[d]) continue;
    spectral::resample_bins(source.amplitudes(d), source.n, s, n);
    spectral::resample_bins(reference.amplitudes(d), reference.n, r, n);
    double* dR = out.dR.data() + static_cast<std::size_t>(d) * out.bins;
    for (int k = 0; k < out.bins; ++k) dR[k] = s[k] - r[k];
  }
  return out;
}

StyleDelta pair_delta(const ClipSpectrum& source, const ClipSpectrum& reference, const motion::Motion& target,
                      double ratio_prior) {
  return pair_delta(source, dof_powers(source), reference, dof_powers(reference), target, ratio_prior, true);
}

std::vector<double> blend_weights(std::span<const double> distances, double width) {
  std::vector<double> w(distances.size()), sorted(distances.size());
  blend_weights(distances, width, w, sorted);
  return w;
}

void blend_weights(std::span<const double> distances, double width, std::span<double> w, std::span<double> sorted) {
  assert(w.size() == distances.size() && sorted.size() == distances.size());
  std::fill(w.begin(), w.end(), 1.0);
  if (distances.empty()) return;
  std::copy(distances.begin(), distances.end(), sorted.begin());
  std::sort(sorted.begin(), sorted.end());
  const std::size_t m = sorted.size();
  const double median = m % 2 ? sorted[m / 2] : 0.5 * (sorted[m / 2 - 1] + sorted[m / 2]);
  const double sigma = width * median;
  if (!(sigma > 0)) {
    // Half or more of the distances are 0: σ → 0, whose limit keeps the nearest only.
    for (std::size_t p = 0; p < w.size(); ++p) w[p] = distances[p] == sorted.front() ? 1.0 : 0.0;
    return;
  }
  for (std::size_t p = 0; p < w.size(); ++p) w[p] = dmath::exp(-distances[p] * distances[p] / (2 * sigma * sigma));
  // A narrow kernel can underflow every weight to 0. Every use of the weights divides by
  // their sum, so the same weights times exp(d_min²/2σ²) (the nearest pair at 1) mean
  // the same; taken only then, so the usual weights keep their exact values.
  if (*std::max_element(w.begin(), w.end()) == 0.0) {
    const double d0 = sorted.front();
    for (std::size_t p = 0; p < w.size(); ++p)
      w[p] = dmath::exp(-(distances[p] - d0) * (distances[p] + d0) / (2 * sigma * sigma));
  }
}

double posture_norm(const StyleDelta& x) {
  double norm = 0.0;
  for (std::size_t d = 0; d < x.present.size(); ++d)
    if (x.present[d]) norm += x.dmu[d] * x.dmu[d];
  return std::sqrt(norm);
}

StyleDelta blend_deltas(std::span<const StyleDelta> deltas, std::span<const double> weights) {
  assert(!deltas.empty() && weights.size() == deltas.size());
  const int D = static_cast<int>(deltas.front().present.size()), bins = deltas.front().bins;
  const std::size_t P = deltas.size();
  StyleDelta out;
  out.bins = bins;
  out.present.assign(D, 0);
  out.dR.assign(static_cast<std::size_t>(D) * bins, 0.0);
  out.dmu.assign(D, 0.0);
  out.ratio.assign(D, 1.0);
  // Per-DOF weight sums (a pair lacking a DOF does not vote on it); the mean length.
  std::vector<double> wsum(D, 0.0), log_ratio(D, 0.0), dir(D, 0.0);
  double length = 0.0, length_w = 0.0;
  for (std::size_t p = 0; p < P; ++p) {
    const StyleDelta& x = deltas[p];
    assert(x.bins == bins && static_cast<int>(x.present.size()) == D);
    const double norm = posture_norm(x), w = weights[p];
    if (norm > 0) {
      length += w * norm;
      length_w += w;
    }
    for (int d = 0; d < D; ++d) {
      if (!x.present[d]) continue;
      out.present[d] = 1;
      wsum[d] += w;
      const double* src = x.dR.data() + static_cast<std::size_t>(d) * bins;
      double* dst = out.dR.data() + static_cast<std::size_t>(d) * bins;
      for (int k = 0; k < bins; ++k) dst[k] += w * src[k];
      log_ratio[d] += w * dmath::log(x.ratio[d]);
      if (norm > 0) dir[d] += w * x.dmu[d] / norm;
    }
  }
  double dir_norm2 = 0.0, scale = 0.0;
  for (int d = 0; d < D; ++d) dir_norm2 += dir[d] * dir[d];
  if (dir_norm2 > 0 && length_w > 0) scale = (length / length_w) / std::sqrt(dir_norm2);
  for (int d = 0; d < D; ++d) {
    if (!out.present[d] || !(wsum[d] > 0)) continue;
    double* dst = out.dR.data() + static_cast<std::size_t>(d) * bins;
    for (int k = 0; k < bins; ++k) dst[k] /= wsum[d];
    out.ratio[d] = dmath::exp(log_ratio[d] / wsum[d]);
    out.dmu[d] = dir[d] * scale;
  }
  return out;
}

std::vector<StyleDelta> pair_postures(std::span<const ClipSpectrum* const> clips, std::span<const std::array<int, 2>> pairs,
                                      const motion::Motion& target, double ratio_prior) {
  std::vector<std::vector<double>> power(clips.size());
  for (const auto& [s, r] : pairs)
    for (int c : {s, r})
      if (power[c].empty()) power[c] = dof_powers(*clips[c]);
  std::vector<StyleDelta> out;
  out.reserve(pairs.size());
  for (const auto& [s, r] : pairs) out.push_back(pair_delta(*clips[s], power[s], *clips[r], power[r], target, ratio_prior, false));
  return out;
}

StyleDelta blend_pairs(std::span<const ClipSpectrum* const> clips, std::span<const std::array<int, 2>> pairs,
                       std::span<const double> weights, const motion::Motion& target, double ratio_prior,
                       std::span<const StyleDelta> given_posture) {
  assert(!pairs.empty() && weights.size() == pairs.size());
  assert(given_posture.empty() || given_posture.size() == pairs.size());
  const int D = target.dof_count(), n = target.frame_count, bins = spectral::bin_count(n);
  const std::size_t P = pairs.size();
  // Posture and ratio per pair (D values each), blended as blend_deltas does: the
  // caller's, or made here from each clip's DOF powers (once per clip: a clip is in
  // many pairs).
  const std::vector<StyleDelta> made =
      given_posture.empty() ? pair_postures(clips, pairs, target, ratio_prior) : std::vector<StyleDelta>();
  const std::span<const StyleDelta> posture = given_posture.empty() ? std::span<const StyleDelta>(made) : given_posture;
  StyleDelta out = blend_deltas(posture, weights);
  // ΔR = Σ_p w_p (S_p − R_p) / Σ_p w_p per DOF, gathered per clip: a clip's coefficient
  // is the weight of the pairs it is the styled clip of, minus that of the pairs it is
  // the neutral clip of. One resampling per clip and DOF instead of two per pair.
  std::vector<double> coef(clips.size() * static_cast<std::size_t>(D), 0.0), wsum(D, 0.0);
  for (std::size_t p = 0; p < P; ++p) {
    const auto& [s, r] = pairs[p];
    for (int d = 0; d < D; ++d) {
      if (!posture[p].present[d]) continue;
      const double w = weights[p];
      coef[static_cast<std::size_t>(s) * D + d] += w;
      coef[static_cast<std::size_t>(r) * D + d] -= w;
      wsum[d] += w;
    }
  }
  out.bins = bins;
  out.dR.assign(static_cast<std::size_t>(D) * bins, 0.0);
  for (std::size_t c = 0; c < clips.size(); ++c)
    accumulate_amplitudes(*clips[c], std::span<const double>(coef.data() + c * D, static_cast<std::size_t>(D)), n, out);
  normalize_dR(out, wsum);
  return out;
}

void accumulate_amplitudes(const ClipSpectrum& clip, std::span<const double> coef, int n, StyleDelta& out) {
  std::optional<spectral::BinResampler> onto_target;  // made for the first DOF that needs it
  for (std::size_t d = 0; d < coef.size(); ++d) {
    if (coef[d] == 0.0) continue;
    if (!onto_target) onto_target.emplace(clip.n, n);
    onto_target->accumulate(clip.amplitudes(static_cast<int>(d)), coef[d], out.dR_of_mut(static_cast<int>(d)));
  }
}

void normalize_dR(StyleDelta& out, std::span<const double> wsum) {
  for (std::size_t d = 0; d < wsum.size(); ++d) {
    if (!out.present[d] || !(wsum[d] > 0)) continue;
    for (double& x : out.dR_of_mut(static_cast<int>(d))) x /= wsum[d];
  }
}

}  // namespace stylefill::transfer
