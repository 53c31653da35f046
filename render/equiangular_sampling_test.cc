#include "render/equiangular_sampling.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace ivory {
namespace {

struct Case {
  Eigen::Vector3d origin, dir, light;
  double t_max;
};

std::vector<Case> Cases() {
  return {
      // The light's foot point inside the segment, before it, after it; far and near lights.
      {{0, 0, 0}, {1, 0, 0}, {2, 1, 0}, 5},
      {{0, 0, 0}, {0, 1, 0}, {0.3, -4, 2}, 3},
      {{1, 2, 3}, Eigen::Vector3d(1, 1, 1).normalized(), {40, 50, 60}, 2.5},
      {{0, 0, 0}, {0, 0, 1}, {0.01, 0, 1}, 2},  // nearly on the ray: a sharp peak at t = 1
      {{0, 0, 0}, {0, 0, 1}, {30, 40, 60}, 0.1},
  };
}

// ∫_0^x of the density, composite Simpson, fine enough for the sharpest case's peak.
double IntegratePdf(const EquiangularSegment& s, double x, int n = 200000) {
  const double h = x / n;
  double sum = s.Pdf(0) + s.Pdf(x);
  for (int i = 1; i < n; ++i) sum += (i % 2 ? 4 : 2) * s.Pdf(i * h);
  return sum * h / 3;
}

TEST(EquiangularSegmentTest, DensityIntegratesToOneOverTheSegment) {
  for (const Case& c : Cases()) {
    const EquiangularSegment s(c.origin, c.dir, c.light, c.t_max);
    ASSERT_TRUE(s.Valid());
    EXPECT_NEAR(IntegratePdf(s, c.t_max), 1.0, 1e-6) << "light " << c.light.transpose();
  }
}

TEST(EquiangularSegmentTest, DensityIsInverseSquareDistanceToTheLight) {
  for (const Case& c : Cases()) {
    const EquiangularSegment s(c.origin, c.dir, c.light, c.t_max);
    const double t0 = 0.3 * c.t_max;
    const double d0 = (c.origin + t0 * c.dir - c.light).squaredNorm();
    for (double f : {0.0, 0.1, 0.5, 0.9, 1.0}) {
      const double t = f * c.t_max;
      const double d = (c.origin + t * c.dir - c.light).squaredNorm();
      EXPECT_NEAR(s.Pdf(t) / s.Pdf(t0), d0 / d, 1e-9 * d0 / d);
    }
  }
}

// Samples are in [0, t_max] and distributed as the density: the fraction of samples below
// t = 0.1 .. 0.9 t_max equals the integrated density within 4 binomial standard errors.
TEST(EquiangularSegmentTest, SamplesFollowTheDensity) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const int n = 40000;
  for (const Case& c : Cases()) {
    const EquiangularSegment s(c.origin, c.dir, c.light, c.t_max);
    std::vector<double> samples(n);
    for (double& t : samples) {
      t = s.Sample(uniform(rng));
      ASSERT_GE(t, 0.0);
      ASSERT_LE(t, c.t_max * (1 + 1e-12));
    }
    for (double f : {0.1, 0.3, 0.5, 0.7, 0.9}) {
      const double x = f * c.t_max;
      const double cdf = IntegratePdf(s, x, 20000);
      int below = 0;
      for (double t : samples) below += t < x;
      const double se = std::sqrt(cdf * (1 - cdf) / n);
      EXPECT_NEAR(below / double(n), cdf, 4 * se + 1e-12)
          << "light " << c.light.transpose() << " t " << x;
    }
  }
}

TEST(EquiangularSegmentTest, AnEmptySegmentIsInvalid) {
  EXPECT_FALSE(EquiangularSegment({0, 0, 0}, {1, 0, 0}, {1, 1, 0}, 0).Valid());
  EXPECT_TRUE(EquiangularSegment({0, 0, 0}, {1, 0, 0}, {1, 1, 0}, 1e-6).Valid());
}

}  // namespace
}  // namespace ivory
