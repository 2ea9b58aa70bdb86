#pragma once
// Gaussian smoothing along time, at a cost that does not grow with σ: three running-sum
// box filters whose widths together give the Gaussian's variance (Wells 1986, "Efficient
// synthesis of Gaussian filters by cascaded uniform filters"). Used by windowed and
// generalized transfer to keep the style change a frame gets from jumping when its
// nearest database window does (transfer/windowed.hpp).

#include <array>
#include <cstddef>
#include <span>
#include <vector>

namespace stylefill::spectral {

// The three box widths (odd, ≥ 1, in samples) whose cascade has variance nearest σ²
// (σ in samples). Below σ ≈ 0.58 all three are 1, the identity. σ is capped at 1e6.
std::array<int, 3> box_widths_for_gaussian(double sigma);

// Smooths `data`, `rows` rows of `width` values stored [row][x] (a row is a frame),
// along the rows. The signal is taken as zero outside [0, rows) and every output is
// divided by the filter's mass inside, so a constant stays constant up to rounding at
// the clip's ends (as a truncated, renormalised Gaussian). σ (in rows) is capped at
// `rows`, where the result is already close to the mean. Scratch is kept between
// calls; run() allocates only when a larger clip arrives.
class BoxGaussian {
 public:
  void run(std::span<double> data, int rows, std::size_t width, double sigma);

 private:
  std::vector<double> a_, b_, acc_, mass_a_, mass_b_;
};

}  // namespace stylefill::spectral
