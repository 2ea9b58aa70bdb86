#include "stylefill/transfer/windows.hpp"

#include <cassert>
#include <cmath>
#include <numbers>

#include "stylefill/spectral/spectrum.hpp"
#include "stylefill/transfer/core.hpp"

namespace stylefill::transfer {

int window_frames(double seconds, double fps) {
  int n = static_cast<int>(std::lround(seconds * fps));
  if (n % 2 == 0) ++n;
  return std::max(3, n);
}

std::vector<double> hann_window(int N) {
  assert(N >= 3 && N % 2 == 1);
  std::vector<double> w(N);
  for (int i = 0; i < N; ++i) w[i] = 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * i / (N - 1)));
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
    : N(N_), bins(spectral::bin_count(N_)), dofs(dofs_), w(hann_window(N_)), segment(N_),
      mean(dofs_), R(static_cast<std::size_t>(dofs_) * bins), A(R.size()) {}

void analyze_window(const DofSignals& sig, int t, const spectral::FftPlanPair& plan, spectral::FftScratch& fft,
                    WindowScratch& ws) {
  assert(plan.n == ws.N && sig.dofs == ws.dofs);
  const int h = ws.N / 2;
  double wsum = 0;
  for (double v : ws.w) wsum += v;
  for (int d = 0; d < sig.dofs; ++d) {
    auto R = ws.amplitudes(d);
    auto A = ws.phases(d);
    if (!sig.present[d]) {
      ws.mean[d] = 0;
      std::fill(R.begin(), R.end(), 0.0);
      std::fill(A.begin(), A.end(), 0.0);
      continue;
    }
    const auto g = sig.dof(d);
    double mu = 0;
    for (int u = 0; u < ws.N; ++u) {
      ws.segment[u] = g[mirror_index(t - h + u, sig.frames)];
      mu += ws.w[u] * ws.segment[u];
    }
    mu /= wsum;
    for (int u = 0; u < ws.N; ++u) ws.segment[u] = (ws.segment[u] - mu) * ws.w[u];
    ws.mean[d] = mu;
    spectral::analyze(plan, fft, ws.segment, R, A);
  }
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
