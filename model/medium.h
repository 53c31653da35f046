// A homogeneous chromatic participating medium with a two-lobe Henyey–Greenstein phase function
// (ARCHITECTURE.md §3, paper eq. 3–4).
#ifndef IVORY_MODEL_MEDIUM_H_
#define IVORY_MODEL_MEDIUM_H_

#include "model/rgb.h"

namespace ivory {

// fp(mu) = beta fHG(mu, g1) + (1 - beta) fHG(mu, g2), per channel.
struct TwoLobePhase {
  Rgb beta = Rgb::Constant(0.9);
  Rgb g1 = Rgb::Constant(0.6);
  Rgb g2 = Rgb::Constant(-0.3);
};

struct Medium {
  Rgb sigma_t = Rgb::Constant(1.0);  // extinction, 1/mm
  Rgb albedo = Rgb::Constant(0.99);  // single-scattering albedo
  TwoLobePhase phase;
};

}  // namespace ivory

#endif  // IVORY_MODEL_MEDIUM_H_
