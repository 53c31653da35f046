#include "model/henyey_greenstein.h"

#include <algorithm>
#include <cmath>

#include "model/constants.h"
#include "model/frame.h"

namespace ivory {
namespace {
constexpr double kTwoPi = 2.0 * kPi;
}  // namespace

double HenyeyGreenstein(double mu, double g) {
  const double denom = 1.0 + g * g - 2.0 * g * mu;
  return kInvFourPi * (1.0 - g * g) / (denom * std::sqrt(denom));
}

double HenyeyGreensteinDg(double mu, double g) {
  const double denom = 1.0 + g * g - 2.0 * g * mu;
  return HenyeyGreenstein(mu, g) * (-2.0 * g / (1.0 - g * g) - 3.0 * (g - mu) / denom);
}

double SampleHenyeyGreensteinMu(double g, double u) {
  // The textbook inverse CDF, mu = (1 + g^2 - ((1 - g^2) / (1 + g xi))^2) / (2 g) with
  // xi = 2u - 1, cancels catastrophically as g -> 0. Expanding the numerator and dividing the
  // factor 2g out analytically gives an equivalent expression that is exact for every |g| < 1.
  const double xi = 2.0 * std::clamp(u, 0.0, 1.0) - 1.0;
  const double t = 1.0 + g * xi;
  const double num = xi + 0.5 * g * (3.0 + xi * xi + 2.0 * g * xi + g * g * (xi * xi - 1.0));
  return std::clamp(num / (t * t), -1.0, 1.0);
}

Rgb EvalTwoLobe(const TwoLobePhase& p, double mu) {
  Rgb f;
  for (int c = 0; c < 3; ++c) {
    f[c] = p.beta[c] * HenyeyGreenstein(mu, p.g1[c]) +
           (1.0 - p.beta[c]) * HenyeyGreenstein(mu, p.g2[c]);
  }
  return f;
}

Rgb TwoLobeMeanCosine(const TwoLobePhase& p) { return p.beta * p.g1 + (1.0 - p.beta) * p.g2; }

PhaseSample SampleTwoLobe(const TwoLobePhase& p, const Eigen::Vector3d& incoming, double u_channel,
                          double u_lobe, double u_mu, double u_phi) {
  const int j = std::clamp(static_cast<int>(3.0 * u_channel), 0, 2);
  const double g = u_lobe < p.beta[j] ? p.g1[j] : p.g2[j];
  PhaseSample s;
  s.mu = SampleHenyeyGreensteinMu(g, u_mu);
  s.direction = DirectionAround(incoming, s.mu, kTwoPi * u_phi);
  s.value = EvalTwoLobe(p, s.mu);
  // One-sample MIS over channels and lobes: the density of the whole procedure.
  s.pdf = s.value.mean();
  return s;
}

TwoLobeLogDerivatives TwoLobeLogGradient(const TwoLobePhase& p, double mu) {
  TwoLobeLogDerivatives d;
  for (int c = 0; c < 3; ++c) {
    const double f1 = HenyeyGreenstein(mu, p.g1[c]);
    const double f2 = HenyeyGreenstein(mu, p.g2[c]);
    // fp > 0 for |g| < 1 and 0 <= beta <= 1: each lobe is strictly positive.
    const double inv_fp = 1.0 / (p.beta[c] * f1 + (1.0 - p.beta[c]) * f2);
    d.d_beta[c] = (f1 - f2) * inv_fp;
    d.d_g1[c] = p.beta[c] * HenyeyGreensteinDg(mu, p.g1[c]) * inv_fp;
    d.d_g2[c] = (1.0 - p.beta[c]) * HenyeyGreensteinDg(mu, p.g2[c]) * inv_fp;
  }
  return d;
}

}  // namespace ivory
