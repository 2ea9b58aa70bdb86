#include "stylefill/spectral/sliding.hpp"

#include <cassert>
#include <cmath>
#include <numbers>

namespace stylefill::spectral {

SlidingHann::SlidingHann(int n) : n_(n), bins_(n / 2 + 1) {
  assert(n >= 3 && n % 2 == 1);
  const double alpha = 2.0 * std::numbers::pi / (n - 1);
  const int J = state_size();
  rot_re_.resize(J), rot_im_.resize(J), in_re_.resize(J), in_im_.resize(J);
  for (int j = 0; j < J; ++j) {
    const int k = j % bins_, block = j / bins_;
    const double omega = 2.0 * std::numbers::pi * k / n + (block == 1 ? -alpha : block == 2 ? alpha : 0.0);
    rot_re_[j] = std::cos(omega);
    rot_im_[j] = std::sin(omega);
    // e^{−iωn} reduced first: ω_k·n is a whole number of turns.
    const double wn = std::remainder(omega * n, 2.0 * std::numbers::pi);
    in_re_[j] = block == 0 ? 1.0 : std::cos(wn);
    in_im_[j] = block == 0 ? 0.0 : -std::sin(wn);
  }
  turn_re_.resize(n), turn_im_.resize(n), alpha_re_.resize(n), alpha_im_.resize(n);
  for (int u = 0; u < n; ++u) {
    turn_re_[u] = std::cos(2.0 * std::numbers::pi * u / n);
    turn_im_[u] = std::sin(2.0 * std::numbers::pi * u / n);
    alpha_re_[u] = std::cos(alpha * u);
    alpha_im_[u] = std::sin(alpha * u);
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

void SlidingHann::start(const double* x, double* re, double* im) const {
  const int B = bins_;
  // e^{−iω_k·u} from the table at (k·u mod n), times e^{±iαu} for the two other sums:
  // every twiddle within an ulp or two, whatever n.
  for (int k = 0; k < B; ++k) {
    double s0r = 0, s0i = 0, s1r = 0, s1i = 0, s2r = 0, s2i = 0;
    int m = 0;  // k·u mod n
    for (int u = 0; u < n_; ++u) {
      const double v = x[u], cr = turn_re_[m], ci = -turn_im_[m];  // e^{−iω_k u}
      const double ar = alpha_re_[u], ai = alpha_im_[u];            // e^{iαu}
      s0r += v * cr;
      s0i += v * ci;
      // ω_k − α: e^{−iω_k u}·e^{iαu}; ω_k + α: e^{−iω_k u}·e^{−iαu}.
      s1r += v * (cr * ar - ci * ai);
      s1i += v * (cr * ai + ci * ar);
      s2r += v * (cr * ar + ci * ai);
      s2i += v * (ci * ar - cr * ai);
      m += k;
      if (m >= n_) m -= n_;
    }
    re[k] = s0r, im[k] = s0i;
    re[B + k] = s1r, im[B + k] = s1i;
    re[2 * B + k] = s2r, im[2 * B + k] = s2i;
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
