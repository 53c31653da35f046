// Maps between the optimiser's unconstrained variables u and the physical parameter values of
// the scene file (ARCHITECTURE.md §5, last paragraph). Ceres' line search takes no bounds, so
// every bounded quantity is reached through a smooth bijection from the real line:
//   sigma_t      = e^u                      (paper eq. 24)
//   albedo       = 1 - 10^{-kappa}, kappa = e^u > 0  (paper eq. 22, kappa kept positive by e^u;
//                  resolves the crowding of albedos near 1: u = ln 2 -> 0.99, ln 3 -> 0.999)
//   beta         = sigmoid(u)
//   g (g1, g2)   = 0.99 tanh(u)
//   absorption a = sigmoid(u)
//   diffuse A    = sigmoid(u)
//   blend weight c = u (unconstrained)
#ifndef IVORY_MODEL_PARAMETER_TRANSFORMS_H_
#define IVORY_MODEL_PARAMETER_TRANSFORMS_H_

namespace ivory {

enum class ParameterKind {
  kSigmaT,
  kAlbedo,
  kBeta,
  kG,
  kAbsorption,
  kDiffuseAlbedo,
  kBlendWeight,
};

// Largest |g| the transform reaches (as u -> +-infinity).
constexpr double kMaxAbsG = 0.99;

// Physical values on (or beyond) a bound that the transform reaches only at infinite u are
// clamped before inversion so that ToUnconstrained is always finite:
//   albedo, beta, absorption, diffuse albedo: into [kTransformClampEpsilon,
//     1 - kTransformClampEpsilon] (so albedo 1 -> u = ln 9, albedo 0 -> u ~ -21.6,
//     a sigmoid bound -> |u| ~ 20.7);
//   g: g / 0.99 into [-(1 - eps), 1 - eps] (|g| >= 0.99 -> |u| ~ 10.7);
//   sigma_t: at least kMinSigmaT (sigma_t must be > 0; this only keeps u finite).
constexpr double kTransformClampEpsilon = 1e-9;
constexpr double kMinSigmaT = 1e-12;  // 1/mm

// Physical value of kind k at unconstrained u.
double ToPhysical(ParameterKind k, double u);

// Inverse of ToPhysical, with the clamping above on the bounds.
double ToUnconstrained(ParameterKind k, double physical);

// d ToPhysical(k, u) / d u, for the chain rule from physical gradients to u gradients.
double PhysicalDerivative(ParameterKind k, double u);

// "sigma_t", "albedo", ... for messages.
const char* ParameterKindName(ParameterKind k);

}  // namespace ivory

#endif  // IVORY_MODEL_PARAMETER_TRANSFORMS_H_
