#include "stylefill/spectral/spectrum.hpp"
#include "stylefill/base/dmath.hpp"

#include <cassert>
#include <cmath>
#include <numbers>

namespace stylefill::spectral {

void analyze(const FftPlanPair& plan, FftScratch& scratch, std::span<const double> signal,
             std::span<double> R, std::span<double> A) {
  const int n = plan.n;
  assert(static_cast<int>(signal.size()) == n);
  assert(static_cast<int>(R.size()) == bin_count(n) && A.size() == R.size());
  analyze_amplitudes(plan, scratch, signal, R);
  const auto c = scratch.complex(n);  // the transform analyze_amplitudes left there
  for (int k = 0; k < bin_count(n); ++k) A[k] = dmath::arg(c[k]);
}

double analyze_amplitudes(const FftPlanPair& plan, FftScratch& scratch, std::span<const double> signal,
                          std::span<double> R) {
  const int n = plan.n;
  assert(static_cast<int>(signal.size()) == n && static_cast<int>(R.size()) == bin_count(n));
  auto in = scratch.real(n);
  for (int t = 0; t < n; ++t) in[t] = signal[t];
  forward(plan, scratch);
  const auto c = scratch.complex(n);
  for (int k = 0; k < bin_count(n); ++k) R[k] = dmath::abs(c[k]) * amplitude_scale(k, n);
  return dmath::arg(c[0]);
}

double wrap_phase(double a) {
  const double two_pi = 2 * std::numbers::pi;
  a = std::fmod(a + std::numbers::pi, two_pi);
  if (a < 0) a += two_pi;
  return a - std::numbers::pi;
}

void synthesize(const FftPlanPair& plan, FftScratch& scratch, std::span<const double> R,
                std::span<const double> A, std::span<double> out) {
  const int n = plan.n;
  assert(static_cast<int>(out.size()) == n);
  auto c = scratch.complex(n);
  for (int k = 0; k < bin_count(n); ++k) c[k] = dmath::polar(R[k] / amplitude_scale(k, n), A[k]);
  inverse(plan, scratch);
  const auto r = scratch.real(n);
  for (int t = 0; t < n; ++t) out[t] = r[t];
}

double synthesize_sample(std::span<const double> R, std::span<const double> A, int n, int t) {
  const int bins = bin_count(n);
  // DC and Nyquist are real for a real signal: only their cosine part survives (c2r).
  double v = R[0] * dmath::cos(A[0]);
  const double w = 2.0 * std::numbers::pi * t / n;
  for (int k = 1; k < bins; ++k) v += R[k] * dmath::cos(w * k + A[k]);
  return v;
}

namespace {

// Destination bin k's position on the source bin axis: false above the source's last bin,
// otherwise the bin below it and the fraction past it.
inline bool bin_position(int k, int n_src, int n_dst, int bs, int& i, double& frac) {
  const double x = static_cast<double>(k) * n_src / n_dst;
  if (x > bs - 1) return false;
  i = static_cast<int>(x);
  frac = x - i;
  return true;
}

// The value at that position (the one formula resample_bins and BinResampler share).
inline double bin_value(std::span<const double> src, int bs, int i, double frac) {
  return i + 1 < bs ? src[i] * (1 - frac) + src[i + 1] * frac : src[i];
}

}  // namespace

void resample_bins(std::span<const double> src, int n_src, std::span<double> dst, int n_dst, double beyond) {
  const int bs = bin_count(n_src), bd = bin_count(n_dst);
  assert(static_cast<int>(src.size()) == bs && static_cast<int>(dst.size()) == bd);
  if (n_src == n_dst) {
    for (int k = 0; k < bd; ++k) dst[k] = src[k];
    return;
  }
  for (int k = 0; k < bd; ++k) {
    int i = 0;
    double frac = 0;
    dst[k] = bin_position(k, n_src, n_dst, bs, i, frac) ? bin_value(src, bs, i, frac) : src[bs - 1] * beyond;
  }
}

BinResampler::BinResampler(int n_src, int n_dst, double beyond)
    : bs_(bin_count(n_src)), bd_(bin_count(n_dst)), same_(n_src == n_dst), beyond_(beyond) {
  if (same_) return;
  index_.assign(bd_, -1);
  frac_.assign(bd_, 0.0);
  for (int k = 0; k < bd_; ++k)
    if (!bin_position(k, n_src, n_dst, bs_, index_[k], frac_[k])) index_[k] = -1;
  lo_.resize(bd_);
  hi_.resize(bd_);
  wlo_.resize(bd_);
  whi_.resize(bd_);
  for (int k = 0; k < bd_; ++k) {
    const int i = index_[k];
    if (i < 0) {  // above the source's Nyquist: its last value times beyond
      lo_[k] = hi_[k] = bs_ - 1;
      wlo_[k] = beyond_;
      whi_[k] = 0.0;
    } else if (i + 1 < bs_) {
      lo_[k] = i;
      hi_[k] = i + 1;
      wlo_[k] = 1 - frac_[k];
      whi_[k] = frac_[k];
    } else {  // the last source bin itself
      lo_[k] = hi_[k] = i;
      wlo_[k] = 1.0;
      whi_[k] = 0.0;
    }
  }
}

void BinResampler::apply(std::span<const double> src, std::span<double> dst) const {
  assert(static_cast<int>(src.size()) == bs_ && static_cast<int>(dst.size()) == bd_);
  if (same_) {
    for (int k = 0; k < bd_; ++k) dst[k] = src[k];
    return;
  }
  for (int k = 0; k < bd_; ++k)
    dst[k] = index_[k] >= 0 ? bin_value(src, bs_, index_[k], frac_[k]) : src[bs_ - 1] * beyond_;
}

void BinResampler::accumulate(std::span<const double> src, double k, std::span<double> dst) const {
  assert(static_cast<int>(src.size()) == bs_ && static_cast<int>(dst.size()) == bd_);
  if (same_) {
    for (int b = 0; b < bd_; ++b) dst[b] += k * src[b];
    return;
  }
  const double* s = src.data();
  const int *lo = lo_.data(), *hi = hi_.data();
  const double *wlo = wlo_.data(), *whi = whi_.data();
  double* d = dst.data();
  for (int b = 0; b < bd_; ++b) d[b] += k * (s[lo[b]] * wlo[b] + s[hi[b]] * whi[b]);
}

}  // namespace stylefill::spectral
