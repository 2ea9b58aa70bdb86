#pragma once
// Sliding Hann windows (paper §3.2, Eq. 7) over a motion's DOF signals, and the
// per-window quantities the transfer needs: the window's weighted mean μ per DOF
// (its posture) and the amplitude/phase spectrum of the mean-removed windowed signal
// f = (g − μ)·w. Frames past the clip's ends are mirrored, so every frame has a full
// window and clips shorter than a window need no special case.

#include <span>
#include <vector>

#include "stylefill/motion/motion.hpp"
#include "stylefill/spectral/fft.hpp"
#include "stylefill/spectral/power.hpp"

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

// Caller-owned scratch for one window length, made before any parallel region.
struct WindowScratch {
  explicit WindowScratch(int N, int dofs);
  int N, bins, dofs;
  std::vector<double> w;        // Hann weights
  std::vector<double> segment;  // N samples
  // Per DOF: μ, and R/A of the mean-removed windowed signal, [dof][bin].
  std::vector<double> mean, R, A;
  std::span<double> amplitudes(int d) { return {R.data() + static_cast<std::size_t>(d) * bins, static_cast<std::size_t>(bins)}; }
  std::span<double> phases(int d) { return {A.data() + static_cast<std::size_t>(d) * bins, static_cast<std::size_t>(bins)}; }
};

// Fills ws.mean/R/A for the window centred on frame `t` of `sig`. Needs a plan for
// ws.N. Absent DOFs get zeros. Does not allocate.
void analyze_window(const DofSignals& sig, int t, const spectral::FftPlanPair& plan, spectral::FftScratch& fft,
                    WindowScratch& ws);

// Skeletal power (Eq. 6) of the window last analysed into `ws`, one value per DOF.
void window_power(const WindowScratch& ws, const spectral::PowerSettings& settings, std::span<double> out);

}  // namespace stylefill::transfer
