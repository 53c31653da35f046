#include "model/fresnel.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace ivory {

double FresnelDielectric(double cos_i, double eta) {
  assert(eta >= 1.0);
  // No interface; also avoids 0/0 at grazing incidence, where cos_t = cos_i = 0.
  if (eta <= 1.0) return 0.0;
  cos_i = std::clamp(cos_i, 0.0, 1.0);
  // Snell's law into the denser medium: sin_t = sin_i / eta <= 1, so cos_t is always real.
  const double sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
  const double cos_t = std::sqrt(std::max(0.0, 1.0 - sin2_t));
  const double rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
  const double rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
  return 0.5 * (rs * rs + rp * rp);
}

}  // namespace ivory
