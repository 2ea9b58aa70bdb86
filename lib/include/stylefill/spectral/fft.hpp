#pragma once
// Real transforms of any length, computed by code that does not depend on the CPU: the
// same bits on every x86-64 machine (FFTW picks SIMD codelets per CPU and makes its
// twiddles with libm's sincos, which glibc also picks per CPU). A mixed-radix Stockham
// FFT (radices 4, 2 and the primes up to 31) with twiddles from base/dmath.hpp, and
// Bluestein's chirp transform for lengths with a larger prime factor. An even length
// runs as a complex transform of half the length. Plans are made up front
// (FftPlans::prepare) and then only read, from any number of threads, each with its own
// FftScratch. Nothing allocates after that.

#include <complex>
#include <map>
#include <memory>
#include <span>
#include <vector>

namespace stylefill::spectral {

namespace detail {
struct RealFft;
}

// The plan for one length: forward (real to complex) and inverse (complex to real).
struct FftPlanPair {
  int n = 0;
  std::shared_ptr<const detail::RealFft> fft;
};

// Plans cached per length. prepare() must not run concurrently on the same object;
// find() is read-only and safe from many threads.
class FftPlans {
 public:
  // Creates the plan for length n (n >= 1) if missing. Not thread safe.
  const FftPlanPair& prepare(int n);
  // The plan for n, or nullptr if prepare(n) was never called.
  const FftPlanPair* find(int n) const;
  int max_length() const { return max_n_; }

 private:
  std::map<int, FftPlanPair> plans_;
  int max_n_ = 0;
};

// Per-thread buffers sized for any length up to max_length: the real signal, its n/2 + 1
// bins, and the complex transform's work space (Bluestein's included).
class FftScratch {
 public:
  explicit FftScratch(int max_length);

  std::span<double> real(int n) { return {real_.data(), static_cast<std::size_t>(n)}; }
  std::span<std::complex<double>> complex(int n) {
    return {bins_.data(), static_cast<std::size_t>(n / 2 + 1)};
  }
  int capacity() const { return capacity_; }
  // The complex work space: at least work_size(capacity()) values.
  std::span<std::complex<double>> work() { return {work_.get(), work_size(capacity_)}; }
  // Work space a transform of length n needs, at most 9n.
  static std::size_t work_size(int n);

 private:
  int capacity_ = 0;
  std::vector<double> real_;
  std::vector<std::complex<double>> bins_;
  std::unique_ptr<std::complex<double>[]> work_;
};

// Forward transform of scratch.real(n) into scratch.complex(n) (unnormalised, Eq. 1).
// The DC bin's imaginary part (and the Nyquist bin's for even n) is exactly zero.
void forward(const FftPlanPair& plan, FftScratch& scratch);
// Inverse transform of scratch.complex(n) into scratch.real(n), divided by n (Eq. 4),
// so forward then inverse is the identity up to rounding. The input is read as
// Hermitian: the imaginary parts of DC (and Nyquist for even n) are ignored, which is
// the projection onto Im{f'} = 0 (Eq. 5).
void inverse(const FftPlanPair& plan, FftScratch& scratch);

}  // namespace stylefill::spectral
