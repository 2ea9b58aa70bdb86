#pragma once
// The style difference the core method (Eq. 5) applies to one target clip, on the
// target's DOFs and frequency bins: ΔR = R^s − R^r resampled in Hz onto the target's
// bins, the signed posture change Δμ = μ^s − μ^r, and the per-DOF ratio of the
// styled to the neutral clip's motion amplitude (AC skeletal power, Eq. 6). It comes
// from one (neutral, styled) pair, or is blended over every pair (SourceSelection::blend).

#include <array>
#include <span>
#include <vector>

#include "stylefill/motion/motion.hpp"
#include "stylefill/transfer/core.hpp"

namespace stylefill::transfer {

struct StyleDelta {
  int bins = 0;                // the target's bin count, n/2 + 1
  std::vector<char> present;   // per target DOF: both clips of the pair(s) have it
  std::vector<double> dR;      // [dof][bin], ΔR (bin 0: |μ^s| − |μ^r|, read by DcPolicy::magnitude)
  std::vector<double> dmu;     // [dof], Δμ (rotations: the shorter way round), deg or units
  std::vector<double> ratio;   // [dof], AC amplitude ratio P^s / P^r, clamped to [1/4, 4]
  std::span<const double> dR_of(int d) const {
    return {dR.data() + static_cast<std::size_t>(d) * bins, static_cast<std::size_t>(bins)};
  }
  std::span<double> dR_of_mut(int d) {
    return {dR.data() + static_cast<std::size_t>(d) * bins, static_cast<std::size_t>(bins)};
  }
};

// The delta of one pair: `source` is the styled clip's spectrum and `reference` the
// neutral one's, both on target.dofs (clip_spectrum with that layout). The amplitude
// ratio is (P^s + κm)/(P^r + κm) with m the median power of the reference's moving
// DOFs and κ = `ratio_prior`: a DOF that barely moves in the pair says little about
// how much the style scales motion, so its ratio is pulled toward 1.
StyleDelta pair_delta(const ClipSpectrum& source, const ClipSpectrum& reference, const motion::Motion& target,
                      double ratio_prior = 0.0);

// The same with the clips' dof_powers given; with `with_dR` false it leaves ΔR out
// (bins = 0) and costs O(DOFs): the posture change and the ratio only.
StyleDelta pair_delta(const ClipSpectrum& source, std::span<const double> source_power, const ClipSpectrum& reference,
                      std::span<const double> reference_power, const motion::Motion& target, double ratio_prior,
                      bool with_dR);

// pair_delta(…, with_dR = false) on `dofs` into `out`, reusing its storage: the posture
// change, and with `ratios` the amplitude ratio (else every ratio is 1, and the prior's
// median is not taken). What a style database sums for each of its T² pairs per action.
void pair_posture(const ClipSpectrum& source, std::span<const double> source_power, const ClipSpectrum& reference,
                  std::span<const double> reference_power, const std::vector<motion::DofInfo>& dofs, double ratio_prior,
                  bool ratios, StyleDelta& out);

// Per-DOF motion power (Eq. 6, AC, default PowerSettings) of a clip: what the amplitude
// ratio reads. 0 for an absent DOF.
std::vector<double> dof_powers(const ClipSpectrum& cs);

// Kernel weights of the blend: w_p = exp(−d_p² / (2σ²)) with σ = width · median(d),
// where d are the pairs' skeletal-power distances to the target (not squared). When σ
// is 0 (half the distances or more are 0) only the nearest pairs get a weight, 1, as in
// the limit σ → 0. They are not normalised; when every one would underflow to 0 they
// are scaled so that the nearest pair has 1 (only their ratios matter).
std::vector<double> blend_weights(std::span<const double> distances, double width);

// The same into caller-owned storage (no allocation: the windowed job calls it per frame):
// `weights` and `scratch` have distances.size() elements.
void blend_weights(std::span<const double> distances, double width, std::span<double> weights,
                   std::span<double> scratch);

// The direction-averaged blend: Δμ points along the weighted mean of the pairs' unit
// posture changes Δμ_p/|Δμ_p| and has the weighted mean length Σw|Δμ_p|/Σw (a plain
// mean shrinks the change where the pairs disagree); ΔR is the weighted mean and the
// amplitude ratio the weighted geometric mean. A DOF is present if any pair has it.
// `weights` holds one weight per delta.
StyleDelta blend_deltas(std::span<const StyleDelta> deltas, std::span<const double> weights);

// |Δμ| of a delta over its present DOFs: the length the blends average.
double posture_norm(const StyleDelta& x);

// The blend of blend_deltas over pair_delta of every pair, at the cost of the clips
// rather than the pairs: with T takes per cell a database has T² pairs per action but
// 2T clips, and ΔR is linear in the clips' spectra, so each clip is resampled once.
// `pairs` are (styled, neutral) indices into `clips`; one weight per pair. Equal to the pairwise blend up to rounding (a test holds it to 1e-12).
// `posture`, if given, is pair_delta(..., with_dR = false) of every pair on the target's
// DOFs with this ratio_prior: then only ΔR is computed.
// pair_delta(…, with_dR = false) of every pair on the target's DOFs: each pair's posture
// change and amplitude ratio (each clip's DOF powers computed once).
std::vector<StyleDelta> pair_postures(std::span<const ClipSpectrum* const> clips, std::span<const std::array<int, 2>> pairs,
                                      const motion::Motion& target, double ratio_prior);

StyleDelta blend_pairs(std::span<const ClipSpectrum* const> clips, std::span<const std::array<int, 2>> pairs,
                       std::span<const double> weights, const motion::Motion& target, double ratio_prior,
                       std::span<const StyleDelta> posture = {});

// ΔR of `out` (on the bins of an n-frame target) += coef[d] · the clip's amplitudes of
// DOF d resampled onto those bins, for every DOF with a coefficient (one resampler per
// clip). The blends' per-clip step: ΔR is linear in the clips' spectra.
void accumulate_amplitudes(const ClipSpectrum& clip, std::span<const double> coef, int n, StyleDelta& out);

// ΔR of every present DOF with wsum[d] > 0 divided by wsum[d]: the blends' last step.
void normalize_dR(StyleDelta& out, std::span<const double> wsum);

}  // namespace stylefill::transfer
