#include "stylefill/spectral/fft.hpp"

#include "stylefill/base/dmath.hpp"

#include <algorithm>
#include <cassert>
#include <cstdint>
#include <numbers>

namespace stylefill::spectral {

using cd = std::complex<double>;

namespace {

// Plain products and sums: std::complex's operator* checks for NaN through __muldc3.
inline cd mul(cd a, cd b) { return {a.real() * b.real() - a.imag() * b.imag(), a.real() * b.imag() + a.imag() * b.real()}; }
inline cd conj_mul(cd a, cd b) { return {a.real() * b.real() + a.imag() * b.imag(), a.imag() * b.real() - a.real() * b.imag()}; }
inline cd times_minus_i(cd a) { return {a.imag(), -a.real()}; }

// e^{−2πi·k/n}.
cd root(std::int64_t k, std::int64_t n) {
  double s, c;
  dmath::sincos(-2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(n), s, c);
  return {c, s};
}

constexpr int kLargestRadix = 31;  // a larger prime factor runs through Bluestein

}  // namespace

namespace detail {

// Forward complex DFT of length n, in place: X[k] = Σ_j x[j]·e^{−2πi·jk/n}.
struct ComplexFft {
  int n = 1;
  // Stockham: one stage per radix p; stage s has (p − 1)·m twiddles w^{j·u} (j < m, u ≥ 1,
  // w = e^{−2πi/len}, len = p·m the stage's length) and, for a generic p, its p roots.
  std::vector<int> radices;
  std::vector<cd> twiddles, roots;
  // Bluestein: a power-of-two transform of length M ≥ 2n − 1, the chirp e^{−πi·k²/n}
  // and the transform of its conjugate, divided by M.
  std::unique_ptr<ComplexFft> inner;
  std::vector<cd> chirp, kernel;

  explicit ComplexFft(int length);
  void run(cd* x, cd* work) const;

 private:
  void stockham(cd* x, cd* y) const;
  void bluestein(cd* x, cd* work) const;
};

ComplexFft::ComplexFft(int length) : n(length) {
  int rest = n;
  while (rest % 4 == 0) radices.push_back(4), rest /= 4;
  while (rest % 2 == 0) radices.push_back(2), rest /= 2;
  for (int p = 3; p * p <= rest; p += 2)
    while (rest % p == 0) radices.push_back(p), rest /= p;
  if (rest > 1) radices.push_back(rest);
  if (!radices.empty() && *std::max_element(radices.begin(), radices.end()) > kLargestRadix) {
    radices.clear();
    int M = 1;
    while (M < 2 * n - 1) M *= 2;
    inner = std::make_unique<ComplexFft>(M);
    chirp.resize(static_cast<std::size_t>(n));
    for (std::int64_t k = 0; k < n; ++k) chirp[k] = root((k * k) % (2 * n), 2 * n);
    kernel.assign(static_cast<std::size_t>(M), cd(0, 0));
    kernel[0] = std::conj(chirp[0]);
    for (int k = 1; k < n; ++k) kernel[k] = kernel[M - k] = std::conj(chirp[k]);
    std::vector<cd> work(static_cast<std::size_t>(M));
    inner->run(kernel.data(), work.data());
    for (cd& v : kernel) v *= 1.0 / M;
    return;
  }
  int len = n;
  for (int p : radices) {
    const int m = len / p;
    for (int j = 0; j < m; ++j)
      for (int u = 1; u < p; ++u) twiddles.push_back(root(static_cast<std::int64_t>(j) * u, len));
    if (p != 2 && p != 4)
      for (int r = 0; r < p; ++r) roots.push_back(root(r, p));
    len = m;
  }
}

void ComplexFft::run(cd* x, cd* work) const {
  if (inner) bluestein(x, work);
  else stockham(x, work);
}

// Self-sorting decimation in frequency: a stage of radix p on length len = p·m with
// stride s maps x[q + s·(j + t·m)], t < p, to y[q + s·(p·j + u)] = (Σ_t x_t·ω_p^{t·u})·w^{j·u}.
void ComplexFft::stockham(cd* x, cd* y) const {
  int len = n, s = 1;
  cd* a = x;
  cd* b = y;
  const cd* tw = twiddles.data();
  const cd* ro = roots.data();
  cd in[kLargestRadix];
  for (int p : radices) {
    const int m = len / p;
    for (int j = 0; j < m; ++j) {
      const cd* w = tw + static_cast<std::size_t>(j) * (p - 1);
      for (int q = 0; q < s; ++q) {
        const cd* src = a + q + static_cast<std::size_t>(s) * j;
        cd* dst = b + q + static_cast<std::size_t>(s) * p * j;
        if (p == 2) {
          const cd a0 = src[0], a1 = src[static_cast<std::size_t>(s) * m];
          dst[0] = a0 + a1;
          dst[s] = mul(a0 - a1, w[0]);
        } else if (p == 4) {
          const std::size_t sm = static_cast<std::size_t>(s) * m;
          const cd a0 = src[0], a1 = src[sm], a2 = src[2 * sm], a3 = src[3 * sm];
          const cd t0 = a0 + a2, t1 = a0 - a2, t2 = a1 + a3, t3 = times_minus_i(a1 - a3);
          dst[0] = t0 + t2;
          dst[s] = mul(t1 + t3, w[0]);
          dst[2 * s] = mul(t0 - t2, w[1]);
          dst[3 * s] = mul(t1 - t3, w[2]);
        } else {
          for (int t = 0; t < p; ++t) in[t] = src[static_cast<std::size_t>(s) * m * t];
          for (int u = 0; u < p; ++u) {
            cd sum = in[0];
            for (int t = 1; t < p; ++t) sum += mul(in[t], ro[(t * u) % p]);
            dst[static_cast<std::size_t>(s) * u] = u == 0 ? sum : mul(sum, w[u - 1]);
          }
        }
      }
    }
    tw += static_cast<std::size_t>(m) * (p - 1);
    if (p != 2 && p != 4) ro += p;
    len = m;
    s *= p;
    std::swap(a, b);
  }
  if (a != x) std::copy(a, a + n, x);
}

// X[k] = c[k]·Σ_j (x[j]·c[j])·conj(c[k − j]), c the chirp: a circular convolution of
// length M, by the inner transform and its conjugate (the kernel holds the 1/M).
void ComplexFft::bluestein(cd* x, cd* work) const {
  const int M = inner->n;
  cd* a = work;
  cd* w = work + M;
  for (int k = 0; k < n; ++k) a[k] = mul(x[k], chirp[k]);
  std::fill(a + n, a + M, cd(0, 0));
  inner->run(a, w);
  for (int k = 0; k < M; ++k) a[k] = std::conj(mul(a[k], kernel[k]));
  inner->run(a, w);
  for (int k = 0; k < n; ++k) x[k] = mul(std::conj(a[k]), chirp[k]);
}

// A real transform of length n: for even n a complex one of length m = n/2 over
// z[k] = x[2k] + i·x[2k+1], split by the half-length twiddles W^k = e^{−2πi·k/n};
// for odd n a complex one of length n.
struct RealFft {
  int n, m;
  ComplexFft c;
  std::vector<cd> half;
  explicit RealFft(int length) : n(length), m(length % 2 == 0 ? length / 2 : length), c(m) {
    if (n % 2 == 0)
      for (int k = 0; k <= m; ++k) half.push_back(root(k, n));
  }
};

}  // namespace detail

const FftPlanPair& FftPlans::prepare(int n) {
  assert(n >= 1);
  auto it = plans_.find(n);
  if (it != plans_.end()) return it->second;
  max_n_ = std::max(max_n_, n);
  return plans_.emplace(n, FftPlanPair{n, std::make_shared<const detail::RealFft>(n)}).first->second;
}

const FftPlanPair* FftPlans::find(int n) const {
  auto it = plans_.find(n);
  return it == plans_.end() ? nullptr : &it->second;
}

std::size_t FftScratch::work_size(int n) { return 9 * static_cast<std::size_t>(std::max(1, n)); }

FftScratch::FftScratch(int max_length)
    : capacity_(std::max(1, max_length)),
      real_(static_cast<std::size_t>(capacity_)),
      bins_(static_cast<std::size_t>(capacity_ / 2 + 1)),
      work_(std::make_unique<std::complex<double>[]>(work_size(capacity_))) {}

namespace {
// A transform's plan and its buffers in the scratch: the signal x, its bins X, the
// complex sequence z of length m and the complex transform's work space w after it.
struct Buffers {
  const detail::RealFft& f;
  std::span<double> x;
  std::span<cd> X;
  cd* z;
  cd* w;
};
Buffers buffers(const FftPlanPair& plan, FftScratch& scratch) {
  const detail::RealFft& f = *plan.fft;
  assert(f.n <= scratch.capacity());
  cd* z = scratch.work().data();
  return {f, scratch.real(f.n), scratch.complex(f.n), z, z + f.m};
}
}  // namespace

void forward(const FftPlanPair& plan, FftScratch& scratch) {
  const auto [f, x, X, z, w] = buffers(plan, scratch);
  if (f.n % 2 == 1) {
    for (int k = 0; k < f.n; ++k) z[k] = {x[k], 0.0};
    f.c.run(z, w);
    std::copy(z, z + X.size(), X.data());
    X[0].imag(0.0);
    return;
  }
  for (int k = 0; k < f.m; ++k) z[k] = {x[2 * k], x[2 * k + 1]};
  f.c.run(z, w);
  X[0] = {z[0].real() + z[0].imag(), 0.0};
  X[f.m] = {z[0].real() - z[0].imag(), 0.0};
  for (int k = 1; k < f.m; ++k) {
    const cd zk = z[k], zc = std::conj(z[f.m - k]);
    X[k] = (zk + zc) * 0.5 + times_minus_i(mul(f.half[k], (zk - zc) * 0.5));
  }
}

void inverse(const FftPlanPair& plan, FftScratch& scratch) {
  const auto [f, x, X, z, w] = buffers(plan, scratch);
  const double inv = 1.0 / f.m;
  // The inverse transform as conj(DFT(conj(·))): z holds the conjugate throughout.
  if (f.n % 2 == 1) {
    z[0] = {X[0].real(), 0.0};
    for (int k = 1; k <= f.n / 2; ++k) z[k] = std::conj(X[k]), z[f.n - k] = X[k];
    f.c.run(z, w);
    for (int k = 0; k < f.n; ++k) x[k] = z[k].real() * inv;
    return;
  }
  for (int k = 0; k < f.m; ++k) {
    const cd xk = k == 0 ? cd(X[0].real(), 0.0) : X[k];
    const cd xc = k == 0 ? cd(X[f.m].real(), 0.0) : std::conj(X[f.m - k]);
    const cd e = (xk + xc) * 0.5, o = conj_mul((xk - xc) * 0.5, f.half[k]);
    z[k] = std::conj(e + cd(-o.imag(), o.real()));
  }
  f.c.run(z, w);
  for (int k = 0; k < f.m; ++k) {
    x[2 * k] = z[k].real() * inv;
    x[2 * k + 1] = -z[k].imag() * inv;
  }
}

}  // namespace stylefill::spectral
