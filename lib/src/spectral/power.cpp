#include "stylefill/spectral/power.hpp"

#include <cassert>
#include <cmath>

namespace stylefill::spectral {

double drms_power(std::span<const double> R, int n, const PowerSettings& settings) {
  double sum = settings.include_dc ? R[0] * R[0] : 0.0;
  const int bins = static_cast<int>(R.size());
  for (int k = 1; k < bins; ++k) sum += (2 * k == n) ? R[k] * R[k] : 0.5 * R[k] * R[k];
  return std::sqrt(sum);
}

double power_distance2(std::span<const double> a, std::span<const double> b) {
  assert(a.size() == b.size());
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d += (a[i] - b[i]) * (a[i] - b[i]);
  return d;
}

}  // namespace stylefill::spectral
