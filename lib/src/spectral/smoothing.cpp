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

void StreamingBoxGaussian::begin(int rows, std::size_t width, double sigma) {
  rows_ = rows;
  width_ = width;
  const std::array<int, 3> w = box_widths_for_gaussian(std::min(sigma, static_cast<double>(rows)));
  pad_ = 0;
  for (int x : w) pad_ += x / 2;
  // BoxGaussian::run leaves one row, an empty row or one-frame boxes untouched.
  identity_ = rows < 2 || width == 0 || pad_ == 0;
  if (identity_) pad_ = 0;
  n_ = static_cast<long long>(rows) + 2LL * pad_;
  out_.resize(static_cast<std::size_t>(pad_ + 2) * width);
  out_head_ = out_tail_ = next_row_ = 0;
  if (identity_) return;
  stages_.resize(3);
  for (int i = 0; i < 3; ++i) {
    Stage& st = stages_[i];
    st.r = w[i] / 2;
    st.ring.resize(static_cast<std::size_t>(2 * st.r + 2) * width);
    st.acc.assign(width, 0.0);
    st.got = st.emitted = 0;
  }
  zero_.assign(width, 0.0);
  // The filter's mass inside the data at every padded row, as BoxGaussian::run computes it.
  const std::size_t n = static_cast<std::size_t>(n_);
  mass_.assign(n, 0.0);
  mass_b_.resize(n);
  acc1_.resize(1);
  std::fill(mass_.begin() + pad_, mass_.begin() + pad_ + rows, 1.0);
  for (int x : w) {
    box_pass(mass_.data(), mass_b_.data(), static_cast<int>(n), 1, x / 2, acc1_.data());
    mass_.swap(mass_b_);
  }
  for (int i = 0; i < pad_; ++i) feed(0, zero_.data());
}

void StreamingBoxGaussian::push(std::span<const double> row) {
  assert(row.size() == width_ && next_row_ < rows_);
  ++next_row_;
  if (identity_) {
    const std::size_t slot = static_cast<std::size_t>(out_tail_++ % (pad_ + 2));
    std::copy(row.begin(), row.end(), out_.begin() + static_cast<std::ptrdiff_t>(slot * width_));
    return;
  }
  feed(0, row.data());
}

void StreamingBoxGaussian::finish() {
  assert(next_row_ == rows_);
  if (identity_) return;
  for (int i = 0; i < pad_; ++i) feed(0, zero_.data());
  // The inputs are all in: every stage emits what it still owes, in order.
  for (int s = 0; s < 3; ++s) {
    Stage& st = stages_[s];
    while (st.emitted < n_) emit(s, st.emitted);
  }
}

// One input row into stage s: box_pass's running sum, one step per arrival.
void StreamingBoxGaussian::feed(int s, const double* row) {
  Stage& st = stages_[s];
  const long long u = st.got++;
  const std::size_t slots = static_cast<std::size_t>(2 * st.r + 2);
  std::copy(row, row + width_, st.ring.begin() + static_cast<std::ptrdiff_t>((u % slots) * width_));
  if (u < st.r) {
    for (std::size_t x = 0; x < width_; ++x) st.acc[x] += row[x];  // box_pass's first loop
    return;
  }
  emit(s, u - st.r);
}

// Output t of stage s (its input t + r, if inside the domain, has arrived): add that, drop
// input t − r − 1, and pass the sum on.
void StreamingBoxGaussian::emit(int s, long long t) {
  Stage& st = stages_[s];
  assert(t == st.emitted);
  const std::size_t slots = static_cast<std::size_t>(2 * st.r + 2);
  if (t + st.r < n_) {
    const double* in = st.ring.data() + ((t + st.r) % slots) * width_;
    for (std::size_t x = 0; x < width_; ++x) st.acc[x] += in[x];
  }
  if (t - st.r - 1 >= 0) {
    const double* in = st.ring.data() + ((t - st.r - 1) % slots) * width_;
    for (std::size_t x = 0; x < width_; ++x) st.acc[x] -= in[x];
  }
  ++st.emitted;
  if (s + 1 < 3) {
    feed(s + 1, st.acc.data());
    return;
  }
  if (t < pad_ || t >= pad_ + rows_) return;  // outside the data: not a result
  const std::size_t slot = static_cast<std::size_t>(out_tail_++ % (pad_ + 2));
  assert(out_tail_ - out_head_ <= pad_ + 2);
  const double inv = 1.0 / mass_[static_cast<std::size_t>(t)];
  double* dst = out_.data() + slot * width_;
  for (std::size_t x = 0; x < width_; ++x) dst[x] = st.acc[x] * inv;
}

std::span<const double> StreamingBoxGaussian::pop() {
  if (out_head_ == out_tail_) return {};
  const std::size_t slot = static_cast<std::size_t>(out_head_++ % (pad_ + 2));
  return {out_.data() + slot * width_, width_};
}

}  // namespace stylefill::spectral
