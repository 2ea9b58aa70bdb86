#pragma once
// Deterministic elementary functions: the same bits on every x86-64 CPU. glibc's libm
// picks FMA or SSE2 code per CPU for sin, exp, atan2 and the rest, so a fill computed on
// one machine differed in the last bits, and at a borderline contact by whole degrees,
// from the same fill on another. These call SLEEF's "cinz" scalar variants (pure C, no
// FMA, no dispatch): sin, cos, atan2, asin, acos and hypot within 3.5 ulp (as fast as
// glibc's), exp, log and pow within 1.0 ulp. The library calls no libm transcendental
// anywhere else; meta_test checks the binary's imports.
// Linking this also pins Eigen's GEMM blocking (dmath.cpp): Eigen sizes its blocks from
// the CPU's cache sizes, and the block depth changes the order of a product's sums.

#include <complex>

namespace stylefill::dmath {

double sin(double x);
double cos(double x);
// sin and cos of one angle (radians), one range reduction.
void sincos(double x, double& s, double& c);
double atan2(double y, double x);
double asin(double x);  // x in [-1, 1]; NaN outside
double acos(double x);  // x in [-1, 1]; NaN outside
double exp(double x);
double log(double x);
double pow(double x, double y);
double hypot(double x, double y);

// The implementation these bits depend on, e.g. "sleef 3.5.1" (for cache keys).
const char* implementation();

// std::arg, std::abs and std::polar of a complex number, with the functions above.
inline double arg(std::complex<double> z) { return atan2(z.imag(), z.real()); }
inline double abs(std::complex<double> z) { return hypot(z.real(), z.imag()); }
inline std::complex<double> polar(double r, double theta) {
  double s, c;
  sincos(theta, s, c);
  return {r * c, r * s};
}

// The cache sizes (bytes) Eigen's GEMM is blocked for, on every CPU: a common x86-64's
// 32 KiB L1, 1 MiB L2, 8 MiB L3. Set once, at static initialization of dmath.cpp.
inline constexpr long kEigenL1 = 32L << 10, kEigenL2 = 1L << 20, kEigenL3 = 8L << 20;

}  // namespace stylefill::dmath
