// Gaussian smoothing along time by three box filters (spectral/smoothing.hpp): the box
// widths match the Gaussian's variance, the filter keeps constants and zeros, is
// symmetric with unit mass, stays close to a sampled Gaussian (tolerance in
// tests/data/tolerances.json), smooths columns independently, and survives absurd σ.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "stylefill/spectral/smoothing.hpp"
#include "support.hpp"

using namespace stylefill::spectral;
using namespace stylefill;

namespace {

double cascade_variance(const std::array<int, 3>& w) {
  double v = 0;
  for (int x : w) v += (static_cast<double>(x) * x - 1) / 12.0;
  return v;
}

// One column with a unit impulse at `at`, smoothed.
std::vector<double> impulse_response(int rows, int at, double sigma) {
  std::vector<double> v(rows, 0.0);
  v[at] = 1;
  BoxGaussian g;
  g.run(v, rows, 1, sigma);
  return v;
}

}  // namespace

TEST_CASE("smoothing: the three box widths give the Gaussian's variance") {
  for (double sigma : {1.0, 2.5, 7.0, 15.0, 40.0}) {
    CAPTURE(sigma);
    const auto w = box_widths_for_gaussian(sigma);
    for (int x : w) CHECK(x % 2 == 1);
    CHECK(w[2] - w[0] <= 2);
    // One box more or less of the wider width moves the variance by (4·wl + 4)/12.
    CHECK(std::abs(cascade_variance(w) - sigma * sigma) <= (4.0 * w[0] + 4) / 24.0 + 1e-9);
  }
  CHECK(box_widths_for_gaussian(0.3) == std::array<int, 3>{1, 1, 1});
  CHECK(box_widths_for_gaussian(0.0) == std::array<int, 3>{1, 1, 1});
  CHECK(box_widths_for_gaussian(-1.0) == std::array<int, 3>{1, 1, 1});
}

TEST_CASE("smoothing: an impulse spreads into a symmetric bump of unit mass and the Gaussian's width") {
  const double sigma = 15;
  const int rows = 401, at = 200;
  const auto v = impulse_response(rows, at, sigma);
  double mass = 0, var = 0, worst_asym = 0, peak = 0, worst_gauss = 0;
  for (int t = 0; t < rows; ++t) {
    mass += v[t];
    var += v[t] * (t - at) * (t - at);
    worst_asym = std::max(worst_asym, std::abs(v[t] - v[2 * at - t]));
    peak = std::max(peak, v[t]);
    const double g = std::exp(-0.5 * (t - at) * (t - at) / (sigma * sigma)) / (sigma * std::sqrt(2 * M_PI));
    worst_gauss = std::max(worst_gauss, std::abs(v[t] - g));
  }
  CHECK(mass == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(worst_asym < 1e-15);
  CHECK(std::sqrt(var) == doctest::Approx(sigma).epsilon(0.02));
  const double tol = test::tolerances()["box_gaussian_max_rel_to_peak"].get<double>();
  MESSAGE("largest difference to a sampled Gaussian: " << worst_gauss / peak << " of the peak (tolerance " << tol << ")");
  CHECK(worst_gauss / peak < tol);
}

TEST_CASE("smoothing: constants stay constant up to the clip's ends, zeros stay exactly zero, small sigma is the identity") {
  const int rows = 90;
  std::vector<double> c(rows * 2);
  for (int t = 0; t < rows; ++t) {
    c[t * 2] = 3.25;
    c[t * 2 + 1] = 0.0;
  }
  BoxGaussian g;
  g.run(c, rows, 2, 15);
  for (int t = 0; t < rows; ++t) {
    CHECK(c[t * 2] == doctest::Approx(3.25).epsilon(1e-13));
    CHECK(c[t * 2 + 1] == 0.0);
  }
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> r(rows);
  for (double& x : r) x = u(rng);
  const std::vector<double> before = r;
  g.run(r, rows, 1, 0.3);
  CHECK(r == before);
}

TEST_CASE("smoothing: columns are smoothed independently, and an absurd sigma gives the mean, not NaN") {
  const int rows = 60;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-5, 5);
  std::vector<double> two(rows * 2), one(rows);
  for (int t = 0; t < rows; ++t) {
    one[t] = u(rng);
    two[t * 2] = one[t];
    two[t * 2 + 1] = 2 * one[t];  // scaling by 2 is exact, so the sums are too
  }
  BoxGaussian g;
  std::vector<double> mean_in = one;
  g.run(one, rows, 1, 6);
  g.run(two, rows, 2, 6);
  for (int t = 0; t < rows; ++t) {
    CHECK(two[t * 2] == one[t]);
    CHECK(two[t * 2 + 1] == 2 * one[t]);
  }
  double mean = 0, spread_in = 0;
  for (double x : mean_in) mean += x / rows;
  for (double x : mean_in) spread_in = std::max(spread_in, std::abs(x - mean));
  g.run(mean_in, rows, 1, 1e300);
  double spread_out = 0;
  for (double x : mean_in) {
    REQUIRE(std::isfinite(x));
    spread_out = std::max(spread_out, std::abs(x - mean));
  }
  MESSAGE("sigma 1e300 (capped at the clip's length): largest distance to the mean " << spread_out << ", before "
                                                                                    << spread_in);
  CHECK(spread_out < 0.2 * spread_in);  // near-flat
  CHECK(box_widths_for_gaussian(1e300)[0] > 1);  // capped, not overflowed
}

TEST_CASE("smoothing: at the clip's ends the kernel is cut and renormalised") {
  // The interior impulse response is the kernel K; an impulse at t = 0 must come out as
  // K(t) / sum over the clip of K(t - u), the truncated, renormalised kernel.
  const int rows = 120, mid = 60;
  const double sigma = 6;
  const auto k = impulse_response(rows, mid, sigma);
  const auto e = impulse_response(rows, 0, sigma);
  for (int t = 0; t < 40; ++t) {
    double mass = 0;
    for (int u = 0; u < rows; ++u)
      if (mid + t - u >= 0 && mid + t - u < rows) mass += k[mid + t - u];
    CHECK(e[t] == doctest::Approx(k[mid + t] / mass).epsilon(1e-9));
  }
}

TEST_CASE("smoothing: the streaming form gives BoxGaussian's bits, row by row, with lag() rows in flight") {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 3.0);
  // Lengths around the cascade's reach, a one-row clip, and a sigma that is the identity.
  for (const auto& [rows, sigma] : std::vector<std::pair<int, double>>{
           {200, 15.0}, {40, 15.0}, {7, 15.0}, {1, 5.0}, {90, 0.3}, {300, 1e300}, {33, 2.0}}) {
    CAPTURE(rows);
    CAPTURE(sigma);
    const std::size_t width = 5;
    std::vector<double> data(static_cast<std::size_t>(rows) * width);
    for (double& x : data) x = g(rng);
    std::vector<double> whole = data;
    BoxGaussian batch;
    batch.run(whole, rows, width, sigma);
    StreamingBoxGaussian stream;
    stream.begin(rows, width, sigma);
    std::vector<double> out;
    int pushed = 0;
    auto drain = [&] {
      for (auto r = stream.pop(); !r.empty(); r = stream.pop()) {
        const int t = static_cast<int>(out.size() / width);
        // Row t is out once row t + lag() is in (or the stream has finished).
        CHECK((pushed == rows || pushed >= t + 1 + stream.lag()));
        out.insert(out.end(), r.begin(), r.end());
      }
    };
    for (int t = 0; t < rows; ++t) {
      stream.push(std::span<const double>(data.data() + static_cast<std::size_t>(t) * width, width));
      ++pushed;
      drain();
      // Exactly the rows whose lag has passed are out: none early, none late.
      CHECK(static_cast<int>(out.size() / width) == std::max(0, pushed - stream.lag()));
    }
    stream.finish();
    drain();
    REQUIRE(out.size() == whole.size());
    int differ = 0;
    for (std::size_t i = 0; i < out.size(); ++i) differ += out[i] != whole[i];
    CHECK(differ == 0);
  }
}
