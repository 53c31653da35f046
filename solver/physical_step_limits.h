// How far one Gauss–Newton step may move a parameter, in the parameter's own terms (issue 14):
// a step of 1 in the unconstrained variables is a factor e in σt and 10x in 1 − α, which is how
// a noisy or mis-scaled matrix drove fits out of their physical range. Each limit is turned into
// a largest |Δu| at the current point through the exact transform (both directions; the
// smaller), so that the physical change of a clipped step is at most the limit.
#ifndef IVORY_SOLVER_PHYSICAL_STEP_LIMITS_H_
#define IVORY_SOLVER_PHYSICAL_STEP_LIMITS_H_

#include "model/parameter_transforms.h"

namespace ivory {

struct PhysicalStepLimits {
  double sigma_t_relative = 0.3;           // |Δσt| / σt
  double one_minus_albedo_relative = 0.5;  // |Δ(1 − α)| / (1 − α)
  double phase_absolute = 0.1;             // |Δβ|, |Δg1|, |Δg2|
  double fraction_absolute = 0.1;          // |Δa| (absorption), |ΔA| (diffuse albedo)
  double surface_mm = 0.1;                 // dentin vertex motion per step, mm
  bool IsValid() const {
    return sigma_t_relative > 0 && one_minus_albedo_relative > 0 && phase_absolute > 0 &&
           fraction_absolute > 0 && surface_mm > 0;
  }
};

// Largest |Δu| of a step from u for a parameter of `kind`. `mm_per_unit`: for a blend weight,
// the largest vertex displacement of its mode per unit weight (mm); ignored otherwise. A
// parameter whose limit the transform cannot reach in one direction (a bound) is limited by
// the other; +infinity when neither binds (a mode that moves nothing).
double MaxUnconstrainedStep(ParameterKind kind, double u, const PhysicalStepLimits& limits,
                            double mm_per_unit = 0);

}  // namespace ivory

#endif  // IVORY_SOLVER_PHYSICAL_STEP_LIMITS_H_
