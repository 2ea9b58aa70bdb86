#include "stylefill/base/dmath.hpp"

#include <Eigen/Core>
#include <sleef.h>

namespace stylefill::dmath {

double sin(double x) { return Sleef_cinz_sind1_u35purec(x); }
double cos(double x) { return Sleef_cinz_cosd1_u35purec(x); }
void sincos(double x, double& s, double& c) {
  const Sleef_double_2 r = Sleef_cinz_sincosd1_u35purec(x);
  s = r.x;
  c = r.y;
}
double atan2(double y, double x) { return Sleef_cinz_atan2d1_u35purec(y, x); }
double asin(double x) { return Sleef_cinz_asind1_u35purec(x); }
double acos(double x) { return Sleef_cinz_acosd1_u35purec(x); }
double exp(double x) { return Sleef_cinz_expd1_u10purec(x); }
double log(double x) { return Sleef_cinz_logd1_u10purec(x); }
double pow(double x, double y) { return Sleef_cinz_powd1_u10purec(x, y); }
double hypot(double x, double y) { return Sleef_cinz_hypotd1_u35purec(x, y); }

#define STYLEFILL_STR2(x) #x
#define STYLEFILL_STR(x) STYLEFILL_STR2(x)
const char* implementation() {
  return "sleef " STYLEFILL_STR(SLEEF_VERSION_MAJOR) "." STYLEFILL_STR(SLEEF_VERSION_MINOR) "." STYLEFILL_STR(SLEEF_VERSION_PATCHLEVEL);
}

namespace {
// Runs before main in every program that links this file; Eigen reads the sizes at its
// first product and never queries the CPU once they are set.
const bool kEigenPinned = [] {
  Eigen::setCpuCacheSizes(kEigenL1, kEigenL2, kEigenL3);
  return true;
}();
}  // namespace

}  // namespace stylefill::dmath
