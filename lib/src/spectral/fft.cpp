#include "stylefill/spectral/fft.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cassert>
#include <mutex>
#include <new>

namespace stylefill::spectral {

namespace {
// FFTW's planner (plan creation and destruction) must not run on two threads at once;
// execution may run concurrently with it. Every planner call here takes this lock.
std::mutex& planner_mutex() {
  static std::mutex m;
  return m;
}
}  // namespace

FftPlans::~FftPlans() {
  std::lock_guard<std::mutex> lock(planner_mutex());
  for (auto& [n, p] : plans_) {
    fftw_destroy_plan(static_cast<fftw_plan>(p.r2c));
    fftw_destroy_plan(static_cast<fftw_plan>(p.c2r));
  }
}

const FftPlanPair& FftPlans::prepare(int n) {
  assert(n >= 1);
  auto it = plans_.find(n);
  if (it != plans_.end()) return it->second;
  // Plans are made on aligned buffers; the new-array execute functions then need
  // equally aligned arrays, which FftScratch (fftw_malloc) provides.
  std::lock_guard<std::mutex> lock(planner_mutex());
  double* in = fftw_alloc_real(static_cast<std::size_t>(n));
  fftw_complex* out = fftw_alloc_complex(static_cast<std::size_t>(n / 2 + 1));
  if (!in || !out) throw std::bad_alloc();
  FftPlanPair p;
  p.n = n;
  p.r2c = fftw_plan_dft_r2c_1d(n, in, out, FFTW_ESTIMATE);
  p.c2r = fftw_plan_dft_c2r_1d(n, out, in, FFTW_ESTIMATE | FFTW_DESTROY_INPUT);
  fftw_free(in);
  fftw_free(out);
  max_n_ = std::max(max_n_, n);
  return plans_.emplace(n, p).first->second;
}

const FftPlanPair* FftPlans::find(int n) const {
  auto it = plans_.find(n);
  return it == plans_.end() ? nullptr : &it->second;
}

FftScratch::FftScratch(int max_length) : capacity_(std::max(1, max_length)) {
  real_ = fftw_alloc_real(static_cast<std::size_t>(capacity_));
  complex_ = fftw_alloc_complex(static_cast<std::size_t>(capacity_ / 2 + 1));
  if (!real_ || !complex_) throw std::bad_alloc();
}

FftScratch::~FftScratch() {
  fftw_free(real_);
  fftw_free(complex_);
}

void forward(const FftPlanPair& plan, FftScratch& scratch) {
  assert(plan.n <= scratch.capacity());
  fftw_execute_dft_r2c(static_cast<fftw_plan>(plan.r2c), scratch.real(plan.n).data(),
                       reinterpret_cast<fftw_complex*>(scratch.complex(plan.n).data()));
}

void inverse(const FftPlanPair& plan, FftScratch& scratch) {
  assert(plan.n <= scratch.capacity());
  auto c = scratch.complex(plan.n);
  // The imaginary parts of DC (and Nyquist for even n) must be zero for a real
  // signal; c2r ignores them, which is the projection onto Im{f'} = 0 (Eq. 5).
  fftw_execute_dft_c2r(static_cast<fftw_plan>(plan.c2r), reinterpret_cast<fftw_complex*>(c.data()),
                       scratch.real(plan.n).data());
  const double inv = 1.0 / plan.n;
  for (double& v : scratch.real(plan.n)) v *= inv;
}

}  // namespace stylefill::spectral
