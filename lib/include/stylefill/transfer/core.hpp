#pragma once
// Core spectral style transfer (paper §3.1, Eq. 5): per DOF, the target keeps its
// phases and gets its amplitudes moved by the source–reference difference,
//   R'[ω] = max(0, R[ω] + s[ω]·(R^s[ω] − R^r[ω])),  s[ω] = R[ω] / max R,  A' = A,
// and the inverse transform is real by construction (c2r). Spectra of clips with
// other lengths are compared in Hz: the difference is resampled onto the target's bins.

#include <Eigen/Core>
#include <span>
#include <vector>

#include "stylefill/motion/motion.hpp"
#include "stylefill/spectral/fft.hpp"
#include "stylefill/transfer/settings.hpp"

namespace stylefill::transfer {

// The motion's signal for the DOF described by `key` (same kind, joint and channel):
// its DOF values, or its fixed channel held constant. False if it has neither.
bool dof_signal(const motion::Motion& m, const motion::DofInfo& key, std::span<double> out);

// Whole-clip amplitude spectra of a motion on a given DOF layout, [dof][bin]. A DOF
// the motion lacks is marked absent and contributes no style difference.
struct ClipSpectrum {
  int n = 0;                    // samples per DOF
  int bins = 0;                 // n/2 + 1
  double fs = 0;                // frames per second
  std::vector<char> present;    // per DOF
  std::vector<double> R, A;     // [dof][bin]
  std::vector<double> mean;     // signed mean per DOF
  // When not empty, DOF d's amplitudes are the `bins` values at rows[d], held elsewhere
  // (a LayoutView's: in its database's spectra, its own `extra` or a clip's
  // KeptSpectra), and R and A are empty.
  std::vector<const double*> rows;
  // Whether phases(d) may be read: A holds every DOF's bins.
  bool has_phases() const { return rows.empty() && A.size() == present.size() * static_cast<std::size_t>(bins); }
  // Whether this can be the own spectrum of a target of `frames` frames on `dofs` DOFs
  // (what Eq. 5 rewrites): its length and DOF count, with phases.
  bool fits(int frames, std::size_t dofs) const { return n == frames && present.size() == dofs && has_phases(); }
  std::span<const double> amplitudes(int d) const {
    return {rows.empty() ? R.data() + static_cast<std::size_t>(d) * bins : rows[static_cast<std::size_t>(d)],
            static_cast<std::size_t>(bins)};
  }
  std::span<const double> phases(int d) const { return {A.data() + static_cast<std::size_t>(d) * bins, static_cast<std::size_t>(bins)}; }
};

// Spectra of `m` on `layout` (usually the target's dofs). Plans for m.frame_count must
// be prepared. Without `phases`, A is left empty (R and the means are the same bits).
ClipSpectrum clip_spectrum(const motion::Motion& m, const std::vector<motion::DofInfo>& layout,
                           const spectral::FftPlans& plans, spectral::FftScratch& scratch, bool phases = true);

// Whole-clip skeletal power (Eq. 6) from a clip's spectra, one value per DOF.
Eigen::VectorXd clip_power(const ClipSpectrum& spectrum, const spectral::PowerSettings& settings);

// Eq. 5 for one DOF, in place on the target's amplitudes/phases:
// dR is R^s − R^r on those bins, dmean the signed mean difference (used by
// DcPolicy::signed_mean). Magnitudes stay ≥ 0; phases are untouched except for the
// DC sign under signed_mean.
void apply_eq5(std::span<double> R, std::span<double> A, std::span<const double> dR, double dmean,
               const TransferSettings& settings);

// The DC part of apply_eq5 alone, on the DC slot (R0 = |μ|, A0 ∈ {0, π} its sign):
// inv_peak is 1 / max R over the bins Eq. 5 normalises by (0 for a flat spectrum), dR0
// the DC slot's ΔR (DcPolicy::magnitude), dmean the signed mean change (signed_mean).
void apply_eq5_dc(double& R0, double& A0, double inv_peak, double dR0, double dmean, const TransferSettings& settings);

struct StyleDelta;

// A job: stylize every DOF of `target` with a style difference (Eq. 5 per DOF; with
// settings.ac the AC magnitudes are scaled by the delta's ratio after or instead of Eq. 5).
// The output has the target's frame count, skeleton, root path and fixed channels.
struct CoreTransferJob {
  const motion::Motion* target = nullptr;
  const StyleDelta* delta = nullptr;         // on target->dofs and its bins
  const TransferSettings* settings = nullptr;
  const spectral::FftPlans* plans = nullptr;   // prepared for the target's length
  spectral::FftScratch* scratch = nullptr;
  motion::Motion* output = nullptr;            // a copy of *target, overwritten DOF by DOF
  // Optional: clip_spectrum(*target, target->dofs), computed once by a caller that
  // stylizes the target in many styles; run() then does no forward FFT (same numbers).
  const ClipSpectrum* target_spectrum = nullptr;
  // Checks the job before run(): every pointer set, a target of at least one frame with
  // plans prepared for its length and scratch that holds it, an output of its shape, a
  // delta on its DOFs and bins (and ratios when settings.ac reads them), and a given
  // target spectrum of its length and DOFs. The error names the mismatch.
  Status validate() const;
  void run() const;  // validate() must have passed
};

}  // namespace stylefill::transfer
