#pragma once
// Sliding Hann windows (paper §3.2, Eq. 7) over a motion's DOF signals, and the
// per-window quantities the transfer needs: the window's weighted mean μ per DOF
// (its posture) and the spectrum of the mean-removed windowed signal f = (g − μ)·w
// (amplitudes, each bin's share of the centre sample, and phases when asked). Frames
// past the clip's ends are mirrored, so every frame has a full window and clips shorter
// than a window need no special case.

#include <algorithm>
#include <span>
#include <vector>

#include "stylefill/motion/motion.hpp"
#include "stylefill/spectral/fft.hpp"
#include "stylefill/spectral/power.hpp"
#include "stylefill/spectral/sliding.hpp"

namespace stylefill::transfer {

// Odd window length in frames for `seconds` at `fps` (at least 3).
int window_frames(double seconds, double fps);

// Eq. 7: w[u] = 0.5·(1 − cos(2π(u + h)/(N − 1))) for u = −h..h, N = 2h + 1; w[0] = 1.
std::vector<double> hann_window(int N);

// Index of frame t of an n-frame clip, mirrored at both ends (period 2(n − 1)).
int mirror_index(int t, int n);

// DOF signals of a motion on a fixed layout, [dof][frame], so window extraction
// does not search DOFs per frame. Absent DOFs are marked.
struct DofSignals {
  int dofs = 0;
  int frames = 0;
  std::vector<char> present;
  std::vector<double> values;  // [dof][frame]
  std::span<const double> dof(int d) const {
    return {values.data() + static_cast<std::size_t>(d) * frames, static_cast<std::size_t>(frames)};
  }
};
DofSignals dof_signals(const motion::Motion& m, const std::vector<motion::DofInfo>& layout);

// Caller-owned scratch for one window length, one per thread (it may be made inside a
// parallel region: its FFT plan is made under FFTW's planner lock): the clip it is bound to, mirrored past both ends, and the sliding spectra of its windows
// (spectral::SlidingHann), restarted every restart_period() frames at fixed frames so
// that a window's spectrum has the same bits whichever frames were analysed before it.
struct WindowScratch {
  explicit WindowScratch(int N, int dofs);
  // What one scratch holds for windows of N frames (the bound clip's signals apart):
  // per DOF the sliding sums, R, A and centre; the tables per bin and per frame.
  static std::size_t bytes(int N, int dofs) {
    const std::size_t b = static_cast<std::size_t>(N / 2 + 1);
    return sizeof(double) * (static_cast<std::size_t>(dofs) * b * 9 + b * 22 + static_cast<std::size_t>(N) * 4);
  }
  int N, bins, dofs;
  spectral::SlidingHann sliding;
  std::vector<double> w;  // Hann weights
  // Per DOF: μ, and R/A of the mean-removed windowed signal, [dof][bin] (A only when
  // analyze_window was asked for phases).
  std::vector<double> mean, R, A;
  // Per DOF and bin, [dof][bin]: bin k's share of the window's centre sample,
  // R[k]·cos(2πk·h/N + A[k]), read from the complex bin without its angle; their sum
  // over the AC bins is the centre sample minus μ. Slot 0 is 0 (the DC is μ's).
  std::vector<double> centre;
  std::vector<double> cos_h, sin_h;  // per bin: cos and sin of 2πk·h/N
  std::vector<double> scale;         // per bin: spectral::amplitude_scale
  // Slides between restarts: at least N, so a restart (three FFTs of N) costs no more
  // than the slides it serves (O(bins) each); 256 keeps the sums' drift near 1e-14 of
  // their size.
  int restart_period() const { return std::max(N, 256); }
  double peak_ac(int d) const;       // max over the AC bins of R for DOF d (0 without AC bins)
  std::span<double> amplitudes(int d) { return {R.data() + static_cast<std::size_t>(d) * bins, static_cast<std::size_t>(bins)}; }
  std::span<double> phases(int d) { return {A.data() + static_cast<std::size_t>(d) * bins, static_cast<std::size_t>(bins)}; }

  // Binds the clip whose windows analyze_window reads (copied, mirrored by N/2 frames at
  // both ends, [dof][frames + N − 1]). Allocates only when a longer clip arrives.
  void bind(const DofSignals& sig);
  int frames = 0;
  std::vector<char> present;
  std::vector<double> ext;
  std::vector<double> state_re, state_im;  // [dof][3·bins], valid for the window of frame `position`
  int position = -1;
  std::vector<double> Xre, Xim;  // one DOF's complex bins
};

// What analyze_window fills besides μ and R.
struct WindowParts {
  bool centre = false;  // WindowScratch::centre
  bool phases = false;  // A (an angle per bin; the windowed method needs none, Eq. 5 changes magnitudes)
};

// Fills ws.mean and R (and what `parts` asks for) for the window centred on frame `t`
// of the bound clip. Absent DOFs get zeros. Does not allocate.
void analyze_window(WindowScratch& ws, int t, WindowParts parts);

// Skeletal power (Eq. 6) of the window last analysed into `ws`, one value per DOF.
void window_power(const WindowScratch& ws, const spectral::PowerSettings& settings, std::span<double> out);

}  // namespace stylefill::transfer
