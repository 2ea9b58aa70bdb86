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

// BoxGaussian::run for rows that arrive one at a time, with the same bits, holding only
// the cascade's reach (a few σ of rows of `width` values; the filter's mass is one double
// per row) instead of the whole signal: begin(), then push() rows 0..rows−1 in order and
// finish(); after every push() and after finish(), pop() until empty (required: the
// ready rows have room for one push's). Row t is ready exactly when row t + lag() has
// arrived, or at finish().
// Scratch is kept between streams; a stream allocates only when it is wider or longer.
class StreamingBoxGaussian {
 public:
  void begin(int rows, std::size_t width, double sigma);
  void push(std::span<const double> row);
  void finish();
  // The next smoothed row, or an empty span if none is ready. Valid until the next push().
  std::span<const double> pop();
  int lag() const { return pad_; }

 private:
  struct Stage {
    int r = 0;              // box radius
    std::vector<double> ring;  // the last 2r + 2 inputs
    std::vector<double> acc;
    long long got = 0, emitted = 0;
  };
  void feed(int s, const double* row);
  void emit(int s, long long t);
  int rows_ = 0, pad_ = 0;
  bool identity_ = false;
  long long n_ = 0;  // rows + 2·pad: the padded domain, zero outside the data
  std::size_t width_ = 0;
  std::vector<Stage> stages_;
  std::vector<double> zero_, mass_, mass_b_, acc1_;
  std::vector<double> out_;  // ring of final rows, [slot][x]
  long long out_head_ = 0, out_tail_ = 0, next_row_ = 0;
};

}  // namespace stylefill::spectral
