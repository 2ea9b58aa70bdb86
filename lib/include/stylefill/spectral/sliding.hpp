#pragma once
// Sliding spectra of Hann-windowed segments (paper Eq. 7) of a long signal, in O(bins)
// per step instead of one FFT per window. Eq. 7's w[u] = 0.5 − 0.5·cos(αu), α = 2π/(n − 1),
// is three complex exponentials, so the windowed DFT at bin k is
//   Y[k] = 0.5·S(ω_k) − 0.25·S(ω_k − α) − 0.25·S(ω_k + α),  S(ω) = Σ_u x[u]·e^{−iωu},
// and each S moves one sample along with S ← e^{iω}·(S − x_old + x_new·e^{−iωn}). The
// state of a segment is those 3·bins sums; spectrum() turns it into the spectrum of the
// mean-removed windowed segment, (x − μ)·w, unnormalised like an FFT (spectral::forward).
// A start takes three real FFTs of the segment (x, x·cos αu, x·sin αu), O(n log n), so a
// long window over a short clip (2 s at 10 kHz: n = 20001) costs milliseconds, not the
// O(n·bins) of direct sums.

#include <memory>
#include <vector>

#include "stylefill/spectral/fft.hpp"

namespace stylefill::spectral {

class SlidingHann {
 public:
  // n: odd segment length, at least 3. Makes its FFT plan (under FftPlans' planner lock,
  // so it may be constructed inside a parallel region) and scratch; one object per thread.
  explicit SlidingHann(int n);
  int n() const { return n_; }
  int bins() const { return bins_; }
  // Complex sums per signal: the size of the re and im arrays of one state.
  int state_size() const { return 3 * bins_; }

  // The state of the segment x[0..n), by three FFTs (O(n log n)) in this object's
  // scratch. Does not allocate.
  void start(const double* x, double* re, double* im);
  // From the state of the segment at x − 1 to the one at x: reads x[−1] and x[n − 1].
  void slide(const double* x, double* re, double* im) const;
  // X[k] (k < bins) of (x − μ)·w for the segment whose state is (re, im), and μ, the
  // w-weighted mean Σ w·x / Σ w that was removed.
  double spectrum(const double* re, const double* im, double* Xre, double* Xim) const;

 private:
  int n_ = 0, bins_ = 0;
  double wsum_ = 0;
  // Per sum j (block 0: ω_k, 1: ω_k − α, 2: ω_k + α): e^{iω} and e^{−iωn}.
  std::vector<double> rot_re_, rot_im_, in_re_, in_im_;
  // Per u < n: e^{iαu}.
  std::vector<double> alpha_re_, alpha_im_;
  std::unique_ptr<FftPlans> plans_;      // the r2c plan of length n
  const FftPlanPair* plan_ = nullptr;
  std::unique_ptr<FftScratch> scratch_;
  std::vector<double> W_re_, W_im_;  // DFT of w itself, per bin (what μ contributes)
};

}  // namespace stylefill::spectral
