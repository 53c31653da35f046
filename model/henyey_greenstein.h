// Henyey–Greenstein and two-lobe phase functions: evaluation, sampling and log-derivatives
// (ARCHITECTURE.md §3 media, §4 direction sampling, §5 phase scores).
// Convention: mu = cos of the angle between the propagation directions before and after
// scattering; mu = +1 is forward scattering. Phase functions are densities over solid angle.
#ifndef IVORY_MODEL_HENYEY_GREENSTEIN_H_
#define IVORY_MODEL_HENYEY_GREENSTEIN_H_

#include <Eigen/Core>

#include "model/constants.h"
#include "model/medium.h"
#include "model/rgb.h"

namespace ivory {

constexpr double kInvFourPi = 0.25 / kPi;

// fHG(mu, g) = (1 - g^2) / (4 pi (1 + g^2 - 2 g mu)^{3/2}), |g| < 1.
double HenyeyGreenstein(double mu, double g);

// d fHG / d g at mu (used by the two-lobe log-gradient; exposed for tests and callers that
// need the unnormalised derivative).
double HenyeyGreensteinDg(double mu, double g);

// Inverse-CDF sample of mu for u in [0, 1]: the returned mu in [-1, 1] has density
// 2 pi fHG(mu, g) on [-1, 1]. Written in a form without division by g, so it is exact (no
// cancellation, no special case) down to g = 0, where it reduces to mu = 2u - 1. Monotone in u.
double SampleHenyeyGreensteinMu(double g, double u);

// Per channel beta fHG(mu, g1) + (1 - beta) fHG(mu, g2).
Rgb EvalTwoLobe(const TwoLobePhase& p, double mu);

// Per channel mean cosine E[mu] = beta g1 + (1 - beta) g2 (for HG, E[mu] = g).
Rgb TwoLobeMeanCosine(const TwoLobePhase& p);

struct PhaseSample {
  Eigen::Vector3d direction;  // unit, propagation direction after scattering
  double mu;                  // direction . incoming
  double pdf;                 // solid-angle density = (1/3) sum_c value_c
  Rgb value;                  // EvalTwoLobe(p, mu)
};

// Spectral MIS direction sampling (ARCHITECTURE.md §4): channel j = floor(3 u_channel), lobe 1
// with probability beta_j (u_lobe < beta_j) else lobe 2, mu from that lobe's HG (u_mu),
// phi = 2 pi u_phi; the direction is built around `incoming` (unit propagation direction
// before scattering). value_c / pdf is the weight of this one vertex for channel c (the dentin
// interface term's continuation uses it); the tracer's paths are weighted by the path-level
// channel mixture instead (ARCHITECTURE.md §4).
PhaseSample SampleTwoLobe(const TwoLobePhase& p, const Eigen::Vector3d& incoming, double u_channel,
                          double u_lobe, double u_mu, double u_phi);

// Per channel d ln fp / d beta, d ln fp / d g1, d ln fp / d g2 at mu (ARCHITECTURE.md §5 table;
// the blend weight l or 1 - l is applied by the caller).
struct TwoLobeLogDerivatives {
  Rgb d_beta, d_g1, d_g2;
};
TwoLobeLogDerivatives TwoLobeLogGradient(const TwoLobePhase& p, double mu);

}  // namespace ivory

#endif  // IVORY_MODEL_HENYEY_GREENSTEIN_H_
