#include "model/parameter_transforms.h"

#include <algorithm>
#include <cmath>

namespace ivory {
namespace {

constexpr double kLn10 = 2.30258509299404568402;

// Overflow-free logistic function.
double Sigmoid(double u) {
  if (u >= 0.0) return 1.0 / (1.0 + std::exp(-u));
  const double e = std::exp(u);
  return e / (1.0 + e);
}

double Logit(double p) {
  p = std::clamp(p, kTransformClampEpsilon, 1.0 - kTransformClampEpsilon);
  return std::log(p / (1.0 - p));
}

}  // namespace

double ToPhysical(ParameterKind k, double u) {
  switch (k) {
    case ParameterKind::kSigmaT:
      return std::exp(u);
    case ParameterKind::kAlbedo:
      // 1 - 10^{-kappa} = -expm1(-kappa ln 10): accurate for small kappa (albedo near 0).
      return -std::expm1(-std::exp(u) * kLn10);
    case ParameterKind::kBeta:
    case ParameterKind::kAbsorption:
    case ParameterKind::kDiffuseAlbedo:
      return Sigmoid(u);
    case ParameterKind::kG:
      return kMaxAbsG * std::tanh(u);
    case ParameterKind::kBlendWeight:
      return u;
  }
  return u;  // unreachable: every enumerator is handled above
}

double ToUnconstrained(ParameterKind k, double physical) {
  switch (k) {
    case ParameterKind::kSigmaT:
      return std::log(std::max(physical, kMinSigmaT));
    case ParameterKind::kAlbedo: {
      const double albedo =
          std::clamp(physical, kTransformClampEpsilon, 1.0 - kTransformClampEpsilon);
      // kappa = -log10(1 - albedo), via log1p for accuracy at small albedo.
      const double kappa = -std::log1p(-albedo) / kLn10;
      return std::log(kappa);
    }
    case ParameterKind::kBeta:
    case ParameterKind::kAbsorption:
    case ParameterKind::kDiffuseAlbedo:
      return Logit(physical);
    case ParameterKind::kG: {
      const double bound = 1.0 - kTransformClampEpsilon;
      return std::atanh(std::clamp(physical / kMaxAbsG, -bound, bound));
    }
    case ParameterKind::kBlendWeight:
      return physical;
  }
  return physical;  // unreachable
}

double PhysicalDerivative(ParameterKind k, double u) {
  switch (k) {
    case ParameterKind::kSigmaT:
      return std::exp(u);
    case ParameterKind::kAlbedo: {
      // d/du [1 - 10^{-kappa}] = 10^{-kappa} ln10 kappa, kappa = e^u.
      const double kappa = std::exp(u);
      return std::exp(-kappa * kLn10) * kLn10 * kappa;
    }
    case ParameterKind::kBeta:
    case ParameterKind::kAbsorption:
    case ParameterKind::kDiffuseAlbedo: {
      const double s = Sigmoid(u);
      return s * (1.0 - s);
    }
    case ParameterKind::kG: {
      const double t = std::tanh(u);
      return kMaxAbsG * (1.0 - t * t);
    }
    case ParameterKind::kBlendWeight:
      return 1.0;
  }
  return 1.0;  // unreachable
}

const char* ParameterKindName(ParameterKind k) {
  switch (k) {
    case ParameterKind::kSigmaT:
      return "sigma_t";
    case ParameterKind::kAlbedo:
      return "albedo";
    case ParameterKind::kBeta:
      return "beta";
    case ParameterKind::kG:
      return "g";
    case ParameterKind::kAbsorption:
      return "absorption";
    case ParameterKind::kDiffuseAlbedo:
      return "diffuse_albedo";
    case ParameterKind::kBlendWeight:
      return "blend_weight";
  }
  return "unknown";
}

}  // namespace ivory
