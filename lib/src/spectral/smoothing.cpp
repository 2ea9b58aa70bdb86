#include "stylefill/spectral/smoothing.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace stylefill::spectral {

std::array<int, 3> box_widths_for_gaussian(double sigma) {
  constexpr double n = 3;
  // σ² = n·(w² − 1)/12 for n boxes of width w; beyond kMaxSigma the widths would not fit
  // an int (callers cap σ at the clip's length first).
  constexpr double kMaxSigma = 1e6;
  if (!(sigma > 0)) return {1, 1, 1};
  sigma = std::min(sigma, kMaxSigma);
  // Widths wl and wl + 2 (both odd), m boxes of wl, the rest wl + 2.
  const double ideal = std::sqrt(12.0 * sigma * sigma / n + 1.0);
  double wl = std::floor(ideal);
  if (std::fmod(wl, 2.0) == 0) wl -= 1;
  wl = std::max(wl, 1.0);
  const double mi = (12.0 * sigma * sigma - n * wl * wl - 4.0 * n * wl - 3.0 * n) / (-4.0 * wl - 4.0);
  const int m = static_cast<int>(std::clamp(std::round(mi), 0.0, n));
  std::array<int, 3> w{};
  for (int i = 0; i < 3; ++i) w[i] = static_cast<int>(i < m ? wl : wl + 2);
  return w;
}

namespace {

// out[t] = Σ in[u] for u in [t − r, t + r], rows of `width` values, zero outside [0, n).
void box_pass(const double* in, double* out, int n, std::size_t width, int r, double* acc) {
  std::fill(acc, acc + width, 0.0);
  for (int u = 0; u < std::min(r, n); ++u)
    for (std::size_t x = 0; x < width; ++x) acc[x] += in[static_cast<std::size_t>(u) * width + x];
  for (int t = 0; t < n; ++t) {
    if (t + r < n)
      for (std::size_t x = 0; x < width; ++x) acc[x] += in[static_cast<std::size_t>(t + r) * width + x];
    if (t - r - 1 >= 0)
      for (std::size_t x = 0; x < width; ++x) acc[x] -= in[static_cast<std::size_t>(t - r - 1) * width + x];
    std::copy(acc, acc + width, out + static_cast<std::size_t>(t) * width);
  }
}

}  // namespace

void BoxGaussian::run(std::span<double> data, int rows, std::size_t width, double sigma) {
  assert(data.size() == static_cast<std::size_t>(rows) * width);
  if (rows < 2 || width == 0) return;
  const std::array<int, 3> w = box_widths_for_gaussian(std::min(sigma, static_cast<double>(rows)));
  int pad = 0;
  for (int x : w) pad += x / 2;
  if (pad == 0) return;
  // Padded by the cascade's reach on both sides, so no pass loses what spreads out.
  const int n = rows + 2 * pad;
  const std::size_t cells = static_cast<std::size_t>(n) * width;
  a_.assign(cells, 0.0);
  b_.resize(cells);
  acc_.resize(std::max<std::size_t>(width, 1));
  mass_a_.assign(static_cast<std::size_t>(n), 0.0);
  mass_b_.resize(static_cast<std::size_t>(n));
  std::copy(data.begin(), data.end(), a_.begin() + static_cast<std::ptrdiff_t>(pad * width));
  std::fill(mass_a_.begin() + pad, mass_a_.begin() + pad + rows, 1.0);
  for (int x : w) {
    box_pass(a_.data(), b_.data(), n, width, x / 2, acc_.data());
    a_.swap(b_);
    box_pass(mass_a_.data(), mass_b_.data(), n, 1, x / 2, acc_.data());
    mass_a_.swap(mass_b_);
  }
  for (int t = 0; t < rows; ++t) {
    const double inv = 1.0 / mass_a_[static_cast<std::size_t>(t + pad)];
    const double* src = a_.data() + static_cast<std::size_t>(t + pad) * width;
    double* dst = data.data() + static_cast<std::size_t>(t) * width;
    for (std::size_t x = 0; x < width; ++x) dst[x] = src[x] * inv;
  }
}

}  // namespace stylefill::spectral
