#include "model/parameter_transforms.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace ivory {
namespace {

const std::vector<ParameterKind>& AllKinds() {
  static const std::vector<ParameterKind> kinds = {
      ParameterKind::kSigmaT,     ParameterKind::kAlbedo,     ParameterKind::kBeta,
      ParameterKind::kG,          ParameterKind::kAbsorption, ParameterKind::kDiffuseAlbedo,
      ParameterKind::kBlendWeight};
  return kinds;
}

TEST(ParameterTransformsTest, KnownValues) {
  EXPECT_NEAR(ToPhysical(ParameterKind::kSigmaT, std::log(2.5)), 2.5, 1e-14);
  // albedo = 1 - 10^{-e^u}: u = ln 2 -> 0.99, u = ln 3 -> 0.999, u = 0 -> 0.9.
  EXPECT_NEAR(ToPhysical(ParameterKind::kAlbedo, std::log(2.0)), 0.99, 1e-14);
  EXPECT_NEAR(ToPhysical(ParameterKind::kAlbedo, std::log(3.0)), 0.999, 1e-14);
  EXPECT_NEAR(ToPhysical(ParameterKind::kAlbedo, 0.0), 0.9, 1e-14);
  EXPECT_NEAR(ToPhysical(ParameterKind::kBeta, 0.0), 0.5, 1e-15);
  EXPECT_NEAR(ToPhysical(ParameterKind::kBeta, std::log(3.0)), 0.75, 1e-15);
  EXPECT_NEAR(ToPhysical(ParameterKind::kG, 0.5), 0.99 * std::tanh(0.5), 1e-15);
  EXPECT_NEAR(ToPhysical(ParameterKind::kAbsorption, -std::log(4.0)), 0.2, 1e-15);
  EXPECT_NEAR(ToPhysical(ParameterKind::kDiffuseAlbedo, std::log(4.0)), 0.8, 1e-15);
  EXPECT_EQ(ToPhysical(ParameterKind::kBlendWeight, -0.37), -0.37);
}

TEST(ParameterTransformsTest, RangesAreRespected) {
  for (double u : {-800.0, -50.0, -3.0, 0.0, 2.0, 50.0, 800.0}) {
    EXPECT_GE(ToPhysical(ParameterKind::kSigmaT, u), 0.0);
    const double albedo = ToPhysical(ParameterKind::kAlbedo, u);
    EXPECT_GE(albedo, 0.0);
    EXPECT_LE(albedo, 1.0);
    for (ParameterKind k :
         {ParameterKind::kBeta, ParameterKind::kAbsorption, ParameterKind::kDiffuseAlbedo}) {
      const double s = ToPhysical(k, u);
      EXPECT_GE(s, 0.0) << u;
      EXPECT_LE(s, 1.0) << u;
      EXPECT_FALSE(std::isnan(s));
    }
    EXPECT_LE(std::abs(ToPhysical(ParameterKind::kG, u)), kMaxAbsG);
  }
}

TEST(ParameterTransformsTest, RoundTripFromPhysical) {
  struct Case {
    ParameterKind kind;
    std::vector<double> values;
  };
  const std::vector<Case> cases = {
      {ParameterKind::kSigmaT, {1e-3, 0.5, 1.0, 2.3, 40.0, 1e4}},
      {ParameterKind::kAlbedo, {1e-6, 0.01, 0.3, 0.9, 0.99, 0.995, 0.9999, 1.0 - 1e-8}},
      {ParameterKind::kBeta, {1e-6, 0.1, 0.5, 0.9, 1.0 - 1e-7}},
      {ParameterKind::kG, {-0.98, -0.3, 0.0, 0.6, 0.95, 0.989}},
      {ParameterKind::kAbsorption, {1e-4, 0.5, 0.99}},
      {ParameterKind::kDiffuseAlbedo, {0.02, 0.3, 0.8}},
      {ParameterKind::kBlendWeight, {-2.0, 0.0, 0.7}},
  };
  for (const Case& c : cases) {
    for (double x : c.values) {
      const double u = ToUnconstrained(c.kind, x);
      ASSERT_TRUE(std::isfinite(u)) << ParameterKindName(c.kind) << " " << x;
      const double back = ToPhysical(c.kind, u);
      // For values near 1, compare the distance to the bound (where the transform is designed
      // to be well conditioned).
      EXPECT_NEAR(back, x, 1e-12 * std::max(1.0, std::abs(x))) << ParameterKindName(c.kind);
      if (x > 0.5 && x < 1.0 && c.kind != ParameterKind::kG && c.kind != ParameterKind::kSigmaT &&
          c.kind != ParameterKind::kBlendWeight) {
        EXPECT_NEAR((1.0 - back) / (1.0 - x), 1.0, 1e-6) << ParameterKindName(c.kind) << " " << x;
      }
    }
  }
}

TEST(ParameterTransformsTest, RoundTripFromUnconstrained) {
  for (ParameterKind k : AllKinds()) {
    for (double u : {-5.0, -1.3, -0.2, 0.0, 0.4, 1.7, 2.1, 3.0}) {
      // Albedos above 1 - 1e-9 (u > ln 9) are clamped by ToUnconstrained; beyond u ~ 2.75
      // (kappa ~ 15.6) 1 - 10^{-kappa} is not even representable below 1 in double.
      const double expected = k == ParameterKind::kAlbedo ? std::min(u, std::log(9.0)) : u;
      EXPECT_NEAR(ToUnconstrained(k, ToPhysical(k, u)), expected, 1e-8)
          << ParameterKindName(k) << " u = " << u;
    }
  }
}

TEST(ParameterTransformsTest, BoundaryValuesClampToFiniteU) {
  const double eps = kTransformClampEpsilon;
  // Albedo 1 -> 1 - eps -> kappa = 9 -> u = ln 9; albedo 0 -> eps.
  EXPECT_NEAR(ToUnconstrained(ParameterKind::kAlbedo, 1.0), std::log(9.0), 1e-6);
  EXPECT_NEAR(ToUnconstrained(ParameterKind::kAlbedo, 1.5), std::log(9.0), 1e-6);
  EXPECT_NEAR(ToPhysical(ParameterKind::kAlbedo, ToUnconstrained(ParameterKind::kAlbedo, 0.0)), eps,
              1e-15);
  for (ParameterKind k :
       {ParameterKind::kBeta, ParameterKind::kAbsorption, ParameterKind::kDiffuseAlbedo}) {
    const double hi = ToUnconstrained(k, 1.0);
    const double lo = ToUnconstrained(k, 0.0);
    EXPECT_NEAR(hi, std::log((1.0 - eps) / eps), 1e-6) << ParameterKindName(k);
    EXPECT_NEAR(lo, -hi, 1e-6) << ParameterKindName(k);
    EXPECT_NEAR(ToPhysical(k, hi), 1.0 - eps, 1e-15);
    EXPECT_NEAR(ToPhysical(k, lo), eps, 1e-15);
  }
  for (double g : {0.99, 0.995, 1.0, -0.99, -1.0}) {
    const double u = ToUnconstrained(ParameterKind::kG, g);
    EXPECT_TRUE(std::isfinite(u)) << g;
    EXPECT_NEAR(std::abs(u), std::atanh(1.0 - eps), 1e-6) << g;
    EXPECT_NEAR(std::abs(ToPhysical(ParameterKind::kG, u)), 0.99 * (1.0 - eps), 1e-15);
  }
  for (double s : {0.0, -1.0}) {
    const double u = ToUnconstrained(ParameterKind::kSigmaT, s);
    EXPECT_TRUE(std::isfinite(u));
    EXPECT_NEAR(ToPhysical(ParameterKind::kSigmaT, u), kMinSigmaT, 1e-24);
  }
}

TEST(ParameterTransformsTest, DerivativeMatchesCentralDifference) {
  for (ParameterKind k : AllKinds()) {
    for (double u : {-6.0, -2.0, -0.5, 0.0, 0.3, 1.0, 2.5, 6.0}) {
      const double h = 1e-6;
      const double fd = (ToPhysical(k, u + h) - ToPhysical(k, u - h)) / (2.0 * h);
      const double analytic = PhysicalDerivative(k, u);
      // Truncation error ~h^2, relative; round-off of the difference ~eps |f| / h, absolute.
      const double tolerance =
          1e-7 * std::abs(fd) + 1e-9 * std::max(1.0, std::abs(ToPhysical(k, u)));
      EXPECT_NEAR(analytic, fd, tolerance) << ParameterKindName(k) << " u = " << u;
      if (k != ParameterKind::kBlendWeight) {
        EXPECT_GE(analytic, 0.0);
      }
    }
  }
}

TEST(ParameterTransformsTest, DerivativeFiniteAtExtremes) {
  for (ParameterKind k : AllKinds()) {
    for (double u : {-700.0, 700.0}) {
      // e^700 ~ 1e304 is still finite; sigmoid, tanh and albedo must not produce inf * 0.
      EXPECT_TRUE(std::isfinite(PhysicalDerivative(k, u))) << ParameterKindName(k) << " " << u;
    }
  }
}

TEST(ParameterTransformsTest, Names) {
  EXPECT_STREQ(ParameterKindName(ParameterKind::kSigmaT), "sigma_t");
  EXPECT_STREQ(ParameterKindName(ParameterKind::kBlendWeight), "blend_weight");
}

}  // namespace
}  // namespace ivory
