#include "solver/physical_step_limits.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ivory {

double MaxUnconstrainedStep(ParameterKind kind, double u, const PhysicalStepLimits& limits,
                            double mm_per_unit) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double x = ToPhysical(kind, u);
  // The physical values a step may reach, below and above x.
  double low = x, high = x;
  switch (kind) {
    case ParameterKind::kSigmaT:
      low = x / (1 + limits.sigma_t_relative);
      high = x * (1 + limits.sigma_t_relative);
      break;
    case ParameterKind::kAlbedo: {
      const double q = 1 - x;  // 1 − α: the quantity a scattering tooth's colour depends on
      low = 1 - q * (1 + limits.one_minus_albedo_relative);
      high = 1 - q / (1 + limits.one_minus_albedo_relative);
      break;
    }
    case ParameterKind::kBeta:
    case ParameterKind::kG:
      low = x - limits.phase_absolute;
      high = x + limits.phase_absolute;
      break;
    case ParameterKind::kAbsorption:
    case ParameterKind::kDiffuseAlbedo:
      low = x - limits.fraction_absolute;
      high = x + limits.fraction_absolute;
      break;
    case ParameterKind::kBlendWeight:
      return mm_per_unit > 0 ? limits.surface_mm / mm_per_unit : kInf;
  }
  // A side beyond the transform's range does not bind (ToUnconstrained clamps it to a far u).
  const bool low_reachable =
      !(kind == ParameterKind::kAlbedo && low <= 0) &&
      !((kind == ParameterKind::kBeta || kind == ParameterKind::kAbsorption ||
         kind == ParameterKind::kDiffuseAlbedo) &&
        low <= 0) &&
      !(kind == ParameterKind::kG && low <= -kMaxAbsG);
  const bool high_reachable =
      !((kind == ParameterKind::kBeta || kind == ParameterKind::kAbsorption ||
         kind == ParameterKind::kDiffuseAlbedo) &&
        high >= 1) &&
      !(kind == ParameterKind::kG && high >= kMaxAbsG);
  double step = kInf;
  if (low_reachable) step = std::min(step, std::abs(u - ToUnconstrained(kind, low)));
  if (high_reachable) step = std::min(step, std::abs(ToUnconstrained(kind, high) - u));
  return step;
}

}  // namespace ivory
