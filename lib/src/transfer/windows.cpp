#include "stylefill/transfer/windows.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

#include "stylefill/spectral/spectrum.hpp"
#include "stylefill/transfer/core.hpp"
#include "stylefill/base/dmath.hpp"

namespace stylefill::transfer {

int window_frames(double seconds, double fps) {
  int n = static_cast<int>(std::lround(seconds * fps));
  if (n % 2 == 0) ++n;
  return std::max(3, n);
}

std::vector<double> hann_window(int N) {
  assert(N >= 3 && N % 2 == 1);
  std::vector<double> w(N);
  for (int i = 0; i < N; ++i) w[i] = 0.5 * (1.0 - dmath::cos(2.0 * std::numbers::pi * i / (N - 1)));
  return w;
}

int mirror_index(int t, int n) {
  if (n <= 1) return 0;
  const int period = 2 * (n - 1);
  int r = t % period;
  if (r < 0) r += period;
  return r < n ? r : period - r;
}

DofSignals dof_signals(const motion::Motion& m, const std::vector<motion::DofInfo>& layout) {
  DofSignals s;
  s.dofs = static_cast<int>(layout.size());
  s.frames = m.frame_count;
  s.present.assign(s.dofs, 0);
  s.values.assign(static_cast<std::size_t>(s.dofs) * s.frames, 0.0);
  for (int d = 0; d < s.dofs; ++d)
    s.present[d] = dof_signal(m, layout[d], {s.values.data() + static_cast<std::size_t>(d) * s.frames,
                                             static_cast<std::size_t>(s.frames)});
  return s;
}

WindowScratch::WindowScratch(int N_, int dofs_)
    : N(N_), bins(spectral::bin_count(N_)), dofs(dofs_), sliding(N_), w(hann_window(N_)), mean(dofs_),
      R(static_cast<std::size_t>(dofs_) * bins), A(R.size()), centre(R.size()), cos_h(bins), sin_h(bins), scale(bins),
      present(dofs_, 0), state_re(static_cast<std::size_t>(dofs_) * sliding.state_size()), state_im(state_re.size()),
      Xre(bins), Xim(bins) {
  for (int k = 0; k < bins; ++k) {
    const double a = 2.0 * std::numbers::pi * k * (N / 2) / N;
    cos_h[k] = dmath::cos(a);
    sin_h[k] = dmath::sin(a);
    scale[k] = spectral::amplitude_scale(k, N);
  }
}

double WindowScratch::peak_ac(int d) const {
  double peak = 0;
  const double* r = R.data() + static_cast<std::size_t>(d) * bins;
  for (int k = 1; k < bins; ++k) peak = std::max(peak, r[k]);
  return peak;
}

void WindowScratch::bind(const DofSignals& sig) {
  assert(sig.dofs == dofs);
  frames = sig.frames;
  present = sig.present;
  const int h = N / 2, L = frames + N - 1;
  ext.resize(static_cast<std::size_t>(dofs) * L);
  for (int d = 0; d < dofs; ++d) {
    if (!present[d]) continue;
    const auto g = sig.dof(d);
    double* e = ext.data() + static_cast<std::size_t>(d) * L;
    for (int j = 0; j < L; ++j) e[j] = g[mirror_index(j - h, frames)];
  }
  position = -1;
}

void analyze_window(WindowScratch& ws, int t, WindowParts parts) {
  assert(t >= 0 && t < ws.frames);
  const int L = ws.frames + ws.N - 1, J = ws.sliding.state_size(), B = ws.bins;
  // Restart at the last multiple of the period at or before t unless the state is between.
  const int t0 = t - t % ws.restart_period();
  const bool restart = ws.position < t0 || ws.position > t;
  for (int d = 0; d < ws.dofs; ++d) {
    double* R = ws.R.data() + static_cast<std::size_t>(d) * B;
    double* A = ws.A.data() + static_cast<std::size_t>(d) * B;
    double* C = ws.centre.data() + static_cast<std::size_t>(d) * B;
    if (!ws.present[d]) {
      ws.mean[d] = 0;
      std::fill(R, R + B, 0.0);
      if (parts.centre) std::fill(C, C + B, 0.0);
      if (parts.phases) std::fill(A, A + B, 0.0);
      continue;
    }
    const double* e = ws.ext.data() + static_cast<std::size_t>(d) * L;
    double* sr = ws.state_re.data() + static_cast<std::size_t>(d) * J;
    double* si = ws.state_im.data() + static_cast<std::size_t>(d) * J;
    int p = ws.position;
    if (restart) {
      ws.sliding.start(e + t0, sr, si);
      p = t0;
    }
    for (; p < t; ++p) ws.sliding.slide(e + p + 1, sr, si);
    const double* Xr = ws.Xre.data();
    const double* Xi = ws.Xim.data();
    ws.mean[d] = ws.sliding.spectrum(sr, si, ws.Xre.data(), ws.Xim.data());
    for (int k = 0; k < B; ++k) R[k] = std::sqrt(Xr[k] * Xr[k] + Xi[k] * Xi[k]) * ws.scale[k];
    if (parts.centre) {
      C[0] = 0;
      for (int k = 1; k < B; ++k) C[k] = (Xr[k] * ws.cos_h[k] - Xi[k] * ws.sin_h[k]) * ws.scale[k];
    }
    if (parts.phases)
      for (int k = 0; k < B; ++k) A[k] = dmath::atan2(Xi[k], Xr[k]);
  }
  ws.position = t;
}

void window_power(const WindowScratch& ws, const spectral::PowerSettings& settings, std::span<double> out) {
  for (int d = 0; d < ws.dofs; ++d) {
    std::span<const double> R(ws.R.data() + static_cast<std::size_t>(d) * ws.bins, ws.bins);
    double p = spectral::drms_power(R, ws.N, {false});
    if (settings.include_dc) p = std::sqrt(p * p + ws.mean[d] * ws.mean[d]);
    out[d] = p;
  }
}

}  // namespace stylefill::transfer
