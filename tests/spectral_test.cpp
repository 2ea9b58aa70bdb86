// Spectral primitives and the core transfer (Eq. 1–6): exact sinusoid amplitudes,
// identity when source equals reference, known magnitude differences, phase kept.
#include <doctest/doctest.h>

#include <bit>
#include <complex>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include "stylefill/spectral/power.hpp"
#include "stylefill/spectral/sliding.hpp"
#include "stylefill/spectral/spectrum.hpp"
#include "stylefill/transfer/core.hpp"

using namespace stylefill;
using namespace stylefill::spectral;

namespace {
constexpr double kPi = std::numbers::pi;

std::vector<double> sinusoid(int n, double amp, int k, double phase, double mean = 0) {
  std::vector<double> s(n);
  for (int t = 0; t < n; ++t) s[t] = mean + amp * std::cos(2 * kPi * k * t / n + phase);
  return s;
}
}  // namespace

TEST_CASE("spectrum: a sinusoid's amplitude and phase are recovered exactly, and DC is the mean") {
  FftPlans plans;
  for (int n : {16, 17, 120, 121}) {
    CAPTURE(n);
    const auto& plan = plans.prepare(n);
    FftScratch scratch(n);
    const auto s = sinusoid(n, 3.5, 4, 0.7, -2.25);
    std::vector<double> R(bin_count(n)), A(bin_count(n));
    analyze(plan, scratch, s, R, A);
    CHECK(R[4] == doctest::Approx(3.5).epsilon(1e-12));
    CHECK(A[4] == doctest::Approx(0.7).epsilon(1e-12));
    CHECK(R[0] == doctest::Approx(2.25).epsilon(1e-12));
    CHECK(signed_dc(R[0], A[0]) == doctest::Approx(-2.25).epsilon(1e-12));
    for (int k = 1; k < bin_count(n); ++k)
      if (k != 4) CHECK(R[k] < 1e-10);
    // Inverse reproduces the signal, and single-sample synthesis agrees.
    std::vector<double> back(n);
    synthesize(plan, scratch, R, A, back);
    for (int t = 0; t < n; ++t) {
      CHECK(back[t] == doctest::Approx(s[t]).epsilon(1e-12));
      CHECK(synthesize_sample(R, A, n, t) == doctest::Approx(s[t]).epsilon(1e-10));
    }
  }
}

TEST_CASE("spectrum: Nyquist bin of an even length and the power vector (Parseval)") {
  FftPlans plans;
  const int n = 32;
  const auto& plan = plans.prepare(n);
  FftScratch scratch(n);
  std::vector<double> s(n);
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  for (double& v : s) v = g(rng);
  std::vector<double> R(bin_count(n)), A(bin_count(n));
  analyze(plan, scratch, s, R, A);
  double mean = 0, ms = 0;
  for (double v : s) mean += v / n;
  for (double v : s) ms += (v - mean) * (v - mean) / n;
  CHECK(drms_power(R, n) == doctest::Approx(std::sqrt(ms)).epsilon(1e-12));
  PowerSettings with_dc;
  with_dc.include_dc = true;
  CHECK(drms_power(R, n, with_dc) == doctest::Approx(std::sqrt(ms + mean * mean)).epsilon(1e-12));
  std::vector<double> back(n);
  synthesize(plan, scratch, R, A, back);
  for (int t = 0; t < n; ++t) CHECK(back[t] == doctest::Approx(s[t]).epsilon(1e-11));
}

TEST_CASE("spectrum: resampling bins by frequency") {
  // A quantity linear in frequency stays linear on another grid.
  const int ns = 20, nd = 50;
  std::vector<double> src(bin_count(ns)), dst(bin_count(nd));
  for (int k = 0; k < bin_count(ns); ++k) src[k] = 3.0 * k / ns;  // 3 × (f / fs)
  resample_bins(src, ns, dst, nd);
  for (int k = 0; k < bin_count(nd); ++k) CHECK(dst[k] == doctest::Approx(3.0 * k / nd));
  // Onto a coarser grid, beyond nothing is lost; above the source Nyquist we get `beyond`.
  std::vector<double> dst2(bin_count(10));
  resample_bins(src, ns, dst2, 10);
  CHECK(dst2[5] == doctest::Approx(src[10]));
}

TEST_CASE("core transfer: Eq. 5 with known magnitudes") {
  transfer::TransferSettings st;
  const int n = 64, bins = bin_count(n);
  std::vector<double> R(bins, 0.0), A(bins, 0.0), dR(bins, 0.0);
  R[0] = 10;  // mean +10
  R[3] = 2;   // the peak AC bin: s = 1
  R[5] = 1;   // s = 0.5
  A[3] = 0.3;
  dR[3] = 1.5;
  dR[5] = -4;  // would go negative: clamped to 0
  dR[7] = 9;   // R = 0 there: s = 0, nothing appears
  transfer::apply_eq5(R, A, dR, -25.0, st);
  CHECK(R[3] == doctest::Approx(3.5));
  CHECK(A[3] == doctest::Approx(0.3));
  CHECK(R[5] == 0.0);
  CHECK(R[7] == 0.0);
  // signed mean: 10 - 25 = -15
  CHECK(signed_dc(R[0], A[0]) == doctest::Approx(-15));
  // Paper's literal policy: s over all bins, DC as a magnitude.
  st.dc = transfer::DcPolicy::magnitude;
  st.s_over_ac = false;
  std::vector<double> R2(bins, 0.0), A2(bins, 0.0), d2(bins, 0.0);
  R2[0] = 90;
  R2[3] = 2;
  d2[0] = 5;
  d2[3] = 4;
  transfer::apply_eq5(R2, A2, d2, 0, st);
  CHECK(R2[0] == doctest::Approx(95));              // s[0] = 1
  CHECK(R2[3] == doctest::Approx(2 + 2.0 / 90 * 4));  // s ≈ 0: the DC-max problem
}

TEST_CASE("spectral: BinResampler gives resample_bins's values bit for bit, for longer, shorter and equal lengths, and accumulates them") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (const auto& [n_src, n_dst] : std::vector<std::pair<int, int>>{{100, 100}, {100, 37}, {37, 100}, {2, 9}, {9, 2},
                                                                      {301, 300}, {300, 301}, {1, 1}, {64, 1000}})
    for (const double beyond : {0.0, 1.0, 0.5}) {
      CAPTURE(n_src);
      CAPTURE(n_dst);
      std::vector<double> src(stylefill::spectral::bin_count(n_src));
      for (double& v : src) v = u(rng);
      std::vector<double> a(stylefill::spectral::bin_count(n_dst)), b(a.size(), -7.0);
      stylefill::spectral::resample_bins(src, n_src, a, n_dst, beyond);
      const stylefill::spectral::BinResampler r(n_src, n_dst, beyond);
      r.apply(src, b);
      for (std::size_t k = 0; k < a.size(); ++k) CHECK(std::bit_cast<std::uint64_t>(a[k]) == std::bit_cast<std::uint64_t>(b[k]));
      r.apply(src, b);  // reusable
      CHECK(a == b);
      // accumulate is dst += k · apply(src), bit for bit (its branch-free form included).
      std::vector<double> acc(a.size());
      for (double& v : acc) v = u(rng);
      const std::vector<double> before = acc;
      r.accumulate(src, -1.25, acc);
      for (std::size_t k = 0; k < a.size(); ++k)
        CHECK(std::bit_cast<std::uint64_t>(acc[k]) == std::bit_cast<std::uint64_t>(before[k] + -1.25 * a[k]));
    }
}

TEST_CASE("sliding spectra: every Hann window's spectrum and mean match an FFT of (x - mu)·w, whatever was analysed before") {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int n : {3, 5, 21, 61}) {
    CAPTURE(n);
    // A long signal with an offset (as root positions have) and a drift.
    const int L = 700;
    std::vector<double> x(L);
    for (int i = 0; i < L; ++i) x[i] = 150.0 + 0.05 * i + g(rng);
    SlidingHann sl(n);
    const int B = sl.bins(), J = sl.state_size();
    std::vector<double> re(J), im(J), Xr(B), Xi(B), fresh_re(J), fresh_im(J);
    FftPlans plans;
    const FftPlanPair& plan = plans.prepare(n);
    FftScratch scratch(n);
    const std::vector<double> w = [&] {
      std::vector<double> v(n);
      for (int u = 0; u < n; ++u) v[u] = 0.5 * (1.0 - std::cos(2.0 * kPi * u / (n - 1)));
      return v;
    }();
    sl.start(x.data(), re.data(), im.data());
    double worst = 0, worst_mu = 0;
    for (int p = 0; p + n <= L; ++p) {
      if (p > 0) sl.slide(x.data() + p, re.data(), im.data());
      const double mu = sl.spectrum(re.data(), im.data(), Xr.data(), Xi.data());
      double ws = 0, wx = 0;
      for (int u = 0; u < n; ++u) ws += w[u], wx += w[u] * x[p + u];
      worst_mu = std::max(worst_mu, std::abs(mu - wx / ws));
      auto in = scratch.real(n);
      for (int u = 0; u < n; ++u) in[u] = (x[p + u] - wx / ws) * w[u];
      forward(plan, scratch);
      const auto c = scratch.complex(n);
      for (int k = 0; k < B; ++k) worst = std::max(worst, std::abs(std::complex<double>(Xr[k], Xi[k]) - c[k]));
    }
    MESSAGE("n " << n << ": largest |X - FFT| " << worst << ", largest |mu - mu_direct| " << worst_mu
                 << " after up to " << L - n << " slides (signal near 150)");
    CHECK(worst < 1e-9);
    CHECK(worst_mu < 1e-11);
    // A restart at a later window gives the slid state's values to rounding.
    sl.start(x.data() + (L - n), fresh_re.data(), fresh_im.data());
    for (int j = 0; j < J; ++j) CHECK(std::abs(fresh_re[j] - re[j]) < 1e-9);
  }
}

TEST_CASE("fft: every length agrees with a long-double DFT, inverse undoes forward, and DC and Nyquist are exactly real") {
  // Lengths 1..130 cover every Stockham radix mix up to 31; 37, 74, 97·2, 997 and 1994
  // have a prime factor above 31 and run through Bluestein; 1024 and 4·3·5·7·2 are long
  // mixed-radix ones.
  std::vector<int> lengths;
  for (int n = 1; n <= 130; ++n) lengths.push_back(n);
  for (int n : {194, 997, 1994, 1024, 840}) lengths.push_back(n);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  FftPlans plans;
  for (int n : lengths) plans.prepare(n);
  FftScratch scratch(plans.max_length());
  double worst = 0, worst_round = 0;
  for (int n : lengths) {
    std::vector<double> x(static_cast<std::size_t>(n));
    for (double& v : x) v = u(rng);
    std::copy(x.begin(), x.end(), scratch.real(n).begin());
    forward(*plans.find(n), scratch);
    const auto X = scratch.complex(n);
    CHECK(X[0].imag() == 0.0);
    if (n % 2 == 0) CHECK(X[n / 2].imag() == 0.0);
    double scale = 0;
    for (double v : x) scale += v * v;
    scale = std::sqrt(scale);
    for (int k = 0; k <= n / 2; ++k) {
      long double re = 0, im = 0;
      for (int j = 0; j < n; ++j) {
        const long double a = -2.0L * std::numbers::pi_v<long double> * ((static_cast<long long>(j) * k) % n) / n;
        re += x[j] * std::cos(a);
        im += x[j] * std::sin(a);
      }
      worst = std::max(worst, static_cast<double>(std::hypot(X[k].real() - re, X[k].imag() - im)) / scale);
    }
    inverse(*plans.find(n), scratch);
    for (int j = 0; j < n; ++j) worst_round = std::max(worst_round, std::abs(scratch.real(n)[j] - x[j]));
  }
  INFO("worst bin error / |x|: " << worst << ", worst round trip: " << worst_round);
  CHECK(worst < 1e-14);
  CHECK(worst_round < 1e-14);
}
