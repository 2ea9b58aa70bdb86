#pragma once
// FFTW3 plans and scratch for per-DOF real transforms. FFTW's planner is not thread
// safe, so plans are made up front (FftPlans::prepare, under a global lock) with
// FFTW_ESTIMATE, which is deterministic, and then only executed (new-array API) from
// any number of threads, each with its own FftScratch. Nothing allocates after that.

#include <complex>
#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

namespace stylefill::spectral {

// Real-to-complex / complex-to-real plan pair for one length.
struct FftPlanPair {
  int n = 0;
  void* r2c = nullptr;  // fftw_plan
  void* c2r = nullptr;  // fftw_plan
};

// Plans cached per length. prepare() must not run concurrently on the same object;
// different FftPlans may prepare on different threads (FFTW's planner is guarded by
// one process-wide lock). find() is read-only and safe from many threads.
class FftPlans {
 public:
  FftPlans() = default;
  ~FftPlans();
  FftPlans(const FftPlans&) = delete;
  FftPlans& operator=(const FftPlans&) = delete;

  // Creates the plans for length n (n >= 1) if missing. Not thread safe.
  const FftPlanPair& prepare(int n);
  // The plans for n, or nullptr if prepare(n) was never called.
  const FftPlanPair* find(int n) const;
  int max_length() const { return max_n_; }

 private:
  std::map<int, FftPlanPair> plans_;
  int max_n_ = 0;
};

// Per-thread aligned buffers sized for the longest prepared length.
class FftScratch {
 public:
  explicit FftScratch(int max_length);
  ~FftScratch();
  FftScratch(const FftScratch&) = delete;
  FftScratch& operator=(const FftScratch&) = delete;

  std::span<double> real(int n) { return {real_, static_cast<std::size_t>(n)}; }
  std::span<std::complex<double>> complex(int n) {
    return {reinterpret_cast<std::complex<double>*>(complex_), static_cast<std::size_t>(n / 2 + 1)};
  }
  int capacity() const { return capacity_; }

 private:
  double* real_ = nullptr;
  void* complex_ = nullptr;  // fftw_complex*
  int capacity_ = 0;
};

// Forward transform of scratch.real(n) into scratch.complex(n) (unnormalised, Eq. 1).
void forward(const FftPlanPair& plan, FftScratch& scratch);
// Inverse transform of scratch.complex(n) into scratch.real(n), divided by n (Eq. 4),
// so forward then inverse is the identity. The input is treated as Hermitian: the
// output is exactly real.
void inverse(const FftPlanPair& plan, FftScratch& scratch);

}  // namespace stylefill::spectral
