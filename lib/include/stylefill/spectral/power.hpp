#pragma once
// Skeletal power (paper Eq. 6): one DRMS value per DOF, the vector that measures how
// alike two motions are regardless of timing. We compute the RMS through Parseval
// from the amplitudes R, so clips and windows of different lengths are comparable:
// P = sqrt(R0² + ½·Σ_{0<k<n/2} R_k² + R_{n/2}²). By default the DC term is left out
// (PowerSettings::include_dc): a mean posture of ±90° would otherwise swamp the motion.

#include <span>

namespace stylefill::spectral {

struct PowerSettings {
  bool include_dc = false;  // count the mean posture as power (the paper's Eq. 6 does)
};

// DRMS power of one DOF from its amplitude spectrum of an n-point signal.
double drms_power(std::span<const double> R, int n, const PowerSettings& settings = {});

// Squared Euclidean distance between two power vectors (the paper's similarity).
double power_distance2(std::span<const double> a, std::span<const double> b);

}  // namespace stylefill::spectral
