#pragma once
// Single-sided amplitude/phase spectra (paper Eq. 1–4). For a signal of n samples
// there are n/2 + 1 bins at frequencies k·fs/n. R[k] is the amplitude of the k-th
// component: a·cos(2πkt/n + φ) gives R[k] = a, A[k] = φ. That is Eq. 2's 2/N for
// 0 < k < n/2; DC (and the Nyquist bin of even n) use 1/N, so a constant c has R[0] = |c|
// — Eq. 2 as printed would double it, which only matters through s = R/max R.

#include <span>
#include <vector>

#include "stylefill/spectral/fft.hpp"

namespace stylefill::spectral {

inline int bin_count(int n) { return n / 2 + 1; }
// Amplitude scale of bin k of an n-point DFT (see above).
inline double amplitude_scale(int k, int n) { return (k == 0 || 2 * k == n) ? 1.0 / n : 2.0 / n; }
inline double bin_frequency(int k, int n, double fs) { return fs * k / n; }

// Amplitude R and phase A (radians) of `signal` (n = signal.size(), a prepared plan).
// R and A have bin_count(n) entries. Uses scratch; does not allocate.
void analyze(const FftPlanPair& plan, FftScratch& scratch, std::span<const double> signal,
             std::span<double> R, std::span<double> A);
// The amplitudes R alone (no phase but the DC slot's, returned: 0 or π, analyze's A[0]).
double analyze_amplitudes(const FftPlanPair& plan, FftScratch& scratch, std::span<const double> signal,
                          std::span<double> R);

// Signed DC: the mean of the signal, which R[0] = |mean| and A[0] ∈ {0, π} encode.
inline double signed_dc(double R0, double A0) { return (A0 > 1.5707963267948966 || A0 < -1.5707963267948966) ? -R0 : R0; }

// A phase difference wrapped into [−π, π).
double wrap_phase(double radians);

// The real signal with amplitudes R and phases A (Eq. 4), written to `out` (n samples).
void synthesize(const FftPlanPair& plan, FftScratch& scratch, std::span<const double> R,
                std::span<const double> A, std::span<double> out);

// One sample t of the signal synthesize() would produce, in O(bins) without a
// transform; used by the windowed transfer, which needs only each window's centre.
double synthesize_sample(std::span<const double> R, std::span<const double> A, int n, int t);

// Resamples a per-bin quantity of an n_src-point spectrum onto the bins of an n_dst-point
// spectrum of the same sampling rate, linearly in frequency; bins above the source's
// Nyquist frequency get the source's last value times `beyond` (0: nothing there).
void resample_bins(std::span<const double> src, int n_src, std::span<double> dst, int n_dst,
                   double beyond = 0.0);

// resample_bins for many signals of one length pair (blend_pairs resamples every DOF of
// a clip onto the target's bins): each bin's source position is worked out once, and
// apply() gives resample_bins's values bit for bit.
class BinResampler {
 public:
  BinResampler(int n_src, int n_dst, double beyond = 0.0);
  void apply(std::span<const double> src, std::span<double> dst) const;
  // dst += k · apply(src), without the intermediate (the same bits as the two steps).
  void accumulate(std::span<const double> src, double k, std::span<double> dst) const;

 private:
  int bs_ = 0, bd_ = 0;
  bool same_ = false;
  double beyond_ = 0.0;
  std::vector<int> index_;     // per destination bin: the source bin below, or -1 above Nyquist
  std::vector<double> frac_;  // and the position's fraction past it
  // accumulate()'s branch-free form: bin b's value is src[lo_[b]]·wlo_[b] + src[hi_[b]]·whi_[b],
  // the same bits as bin_value (a last bin or one above Nyquist gets a zero weight on a
  // repeated index, and amplitudes are finite, so the added 0 changes nothing).
  std::vector<int> lo_, hi_;
  std::vector<double> wlo_, whi_;
};

}  // namespace stylefill::spectral
