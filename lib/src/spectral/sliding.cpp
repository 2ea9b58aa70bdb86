#include "stylefill/spectral/sliding.hpp"
#include "stylefill/base/dmath.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <complex>
#include <numbers>
#include <span>

namespace stylefill::spectral {

SlidingHann::SlidingHann(int n)
    : n_(n), bins_(n / 2 + 1), plans_(std::make_unique<FftPlans>()), scratch_(std::make_unique<FftScratch>(n)) {
  assert(n >= 3 && n % 2 == 1);
  plan_ = &plans_->prepare(n);
  const double alpha = 2.0 * std::numbers::pi / (n - 1);
  const double ca = dmath::cos(alpha), sa = dmath::sin(alpha);
  const int J = state_size();
  rot_re_.resize(J), rot_im_.resize(J), in_re_.resize(J), in_im_.resize(J);
  for (int j = 0; j < J; ++j) {
    const int k = j % bins_, block = j / bins_;
    const double omega = 2.0 * std::numbers::pi * k / n + (block == 1 ? -alpha : block == 2 ? alpha : 0.0);
    rot_re_[j] = dmath::cos(omega);
    rot_im_[j] = dmath::sin(omega);
    // e^{−iωn}, exactly: ω_k·n is k whole turns and α·n = 2π + α, so it is 1 for the
    // bin sums, e^{iα} for ω_k − α and e^{−iα} for ω_k + α.
    in_re_[j] = block == 0 ? 1.0 : ca;
    in_im_[j] = block == 0 ? 0.0 : block == 1 ? sa : -sa;
  }
  alpha_re_.resize(n), alpha_im_.resize(n);
  for (int u = 0; u < n; ++u) {
    alpha_re_[u] = dmath::cos(alpha * u);
    alpha_im_[u] = dmath::sin(alpha * u);
  }
  // W[k] = 0.5·D(ω_k) − 0.25·D(ω_k − α) − 0.25·D(ω_k + α) with the geometric sum
  // D(ω) = Σ_{u<n} e^{−iωu} = (1 − e^{−iωn}) / (1 − e^{−iω}), which is n at ω = 0 and 0
  // at the other bins; ω_k ± α is never a whole turn for n ≥ 3.
  W_re_.assign(bins_, 0.0);
  W_im_.assign(bins_, 0.0);
  W_re_[0] = 0.5 * n;
  for (int j = bins_; j < J; ++j) {
    const int k = j % bins_;
    // (1 − e^{−iωn}) / (1 − e^{−iω}), e^{−iω} = conj(rot).
    const double nr = 1.0 - in_re_[j], ni = -in_im_[j];
    const double dr = 1.0 - rot_re_[j], di = rot_im_[j];
    const double d2 = dr * dr + di * di;
    W_re_[k] -= 0.25 * (nr * dr + ni * di) / d2;
    W_im_[k] -= 0.25 * (ni * dr - nr * di) / d2;
  }
  for (int u = 0; u < n; ++u) wsum_ += 0.5 - 0.5 * alpha_re_[u];
}

void SlidingHann::start(const double* x, double* re, double* im) {
  const int B = bins_;
  const std::span<double> xr = scratch_->real(n_);
  const std::span<const std::complex<double>> X = scratch_->complex(n_);
  // S(ω_k): the DFT of x.
  std::copy(x, x + n_, xr.begin());
  forward(*plan_, *scratch_);
  for (int k = 0; k < B; ++k) re[k] = X[k].real(), im[k] = X[k].imag();
  // C = DFT(x·cos αu) into both other blocks for now; then Sn = DFT(x·sin αu), and
  // S(ω_k ∓ α) = Σ x·e^{±iαu}·e^{−iω_k u} = C[k] ± i·Sn[k].
  for (int u = 0; u < n_; ++u) xr[u] = x[u] * alpha_re_[u];
  forward(*plan_, *scratch_);
  for (int k = 0; k < B; ++k) re[B + k] = re[2 * B + k] = X[k].real(), im[B + k] = im[2 * B + k] = X[k].imag();
  for (int u = 0; u < n_; ++u) xr[u] = x[u] * alpha_im_[u];
  forward(*plan_, *scratch_);
  for (int k = 0; k < B; ++k) {
    const double sr = X[k].real(), si = X[k].imag();
    re[B + k] -= si, im[B + k] += sr;          // C + i·Sn
    re[2 * B + k] += si, im[2 * B + k] -= sr;  // C − i·Sn
  }
}

void SlidingHann::slide(const double* x, double* re, double* im) const {
  const double out = x[-1], in = x[n_ - 1];
  const int J = state_size();
  for (int j = 0; j < J; ++j) {
    const double a = re[j] - out + in * in_re_[j], b = im[j] + in * in_im_[j];
    re[j] = a * rot_re_[j] - b * rot_im_[j];
    im[j] = a * rot_im_[j] + b * rot_re_[j];
  }
}

double SlidingHann::spectrum(const double* re, const double* im, double* Xre, double* Xim) const {
  const int B = bins_;
  const double* r0 = re;
  const double* r1 = re + B;
  const double* r2 = re + 2 * B;
  const double* i0 = im;
  const double* i1 = im + B;
  const double* i2 = im + 2 * B;
  // Y[0] = Σ w·x (real for a real signal).
  const double mu = (0.5 * r0[0] - 0.25 * (r1[0] + r2[0])) / wsum_;
  for (int k = 0; k < B; ++k) {
    Xre[k] = 0.5 * r0[k] - 0.25 * (r1[k] + r2[k]) - mu * W_re_[k];
    Xim[k] = 0.5 * i0[k] - 0.25 * (i1[k] + i2[k]) - mu * W_im_[k];
  }
  return mu;
}

}  // namespace stylefill::spectral
