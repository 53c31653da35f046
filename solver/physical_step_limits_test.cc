#include "solver/physical_step_limits.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ivory {
namespace {

// A step of the returned size, either way, changes the physical value by at most the limit,
// and by the limit itself on at least one side (the limit is the binding one, not a guess).
TEST(PhysicalStepLimitsTest, AStepOfTheLimitMovesTheParameterByTheLimit) {
  PhysicalStepLimits limits;
  struct Case {
    ParameterKind kind;
    double physical;
    double limit;  // on |Δx| / x, |Δ(1−α)| / (1−α) or |Δx|
  };
  const Case cases[] = {
      {ParameterKind::kSigmaT, 0.5, limits.sigma_t_relative},
      {ParameterKind::kSigmaT, 8.0, limits.sigma_t_relative},
      {ParameterKind::kAlbedo, 0.6, limits.one_minus_albedo_relative},
      {ParameterKind::kAlbedo, 0.99, limits.one_minus_albedo_relative},
      {ParameterKind::kBeta, 0.5, limits.phase_absolute},
      {ParameterKind::kG, 0.85, limits.phase_absolute},
      {ParameterKind::kG, -0.2, limits.phase_absolute},
      {ParameterKind::kAbsorption, 0.3, limits.fraction_absolute},
      {ParameterKind::kDiffuseAlbedo, 0.7, limits.fraction_absolute},
  };
  for (const Case& c : cases) {
    const double u = ToUnconstrained(c.kind, c.physical);
    const double du = MaxUnconstrainedStep(c.kind, u, limits);
    ASSERT_TRUE(std::isfinite(du) && du > 0) << ParameterKindName(c.kind);
    double largest = 0;
    for (double sign : {-1.0, 1.0}) {
      const double x = ToPhysical(c.kind, u + sign * du);
      // σt and 1 − α: a factor of at most 1 + r either way (log ratio at most log(1 + r)).
      double change = std::abs(x - c.physical), limit = c.limit;
      if (c.kind == ParameterKind::kSigmaT) change = std::abs(std::log(x / c.physical));
      if (c.kind == ParameterKind::kAlbedo) change = std::abs(std::log((1 - x) / (1 - c.physical)));
      if (c.kind == ParameterKind::kSigmaT || c.kind == ParameterKind::kAlbedo) {
        limit = std::log1p(c.limit);
      }
      EXPECT_LE(change, limit * (1 + 1e-9)) << ParameterKindName(c.kind) << " " << c.physical;
      largest = std::max(largest, change / limit);
    }
    EXPECT_NEAR(largest, 1.0, 1e-9) << ParameterKindName(c.kind) << " " << c.physical;
  }
  // Near a bound only the open side binds: g = 0.95 can rise by at most 0.04 before 0.99.
  const double u = ToUnconstrained(ParameterKind::kG, 0.95);
  const double du = MaxUnconstrainedStep(ParameterKind::kG, u, limits);
  EXPECT_NEAR(ToPhysical(ParameterKind::kG, u - du), 0.85, 1e-9);
  EXPECT_LT(ToPhysical(ParameterKind::kG, u + du), 0.99);
}

TEST(PhysicalStepLimitsTest, BlendWeightsMoveTheSurfaceByTheLimitInMillimetres) {
  PhysicalStepLimits limits;
  limits.surface_mm = 0.1;
  EXPECT_DOUBLE_EQ(MaxUnconstrainedStep(ParameterKind::kBlendWeight, 0.3, limits, 0.8), 0.125);
  EXPECT_TRUE(std::isinf(MaxUnconstrainedStep(ParameterKind::kBlendWeight, 0.3, limits, 0)));
}

}  // namespace
}  // namespace ivory
