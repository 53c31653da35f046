#include "model/fresnel.h"

#include <gtest/gtest.h>

#include <cmath>

#include "model/constants.h"

namespace ivory {
namespace {

constexpr double kDegree = kPi / 180.0;

TEST(FresnelTest, NormalIncidence) {
  // ((eta - 1) / (eta + 1))^2.
  EXPECT_NEAR(FresnelDielectric(1.0, 1.631), 0.0575198, 1e-7);
  EXPECT_NEAR(FresnelDielectric(1.0, 1.5), 0.04, 1e-12);
  EXPECT_NEAR(FresnelDielectric(1.0, 1.33), std::pow(0.33 / 2.33, 2), 1e-12);
}

TEST(FresnelTest, GrazingIsTotalReflection) {
  EXPECT_NEAR(FresnelDielectric(0.0, 1.631), 1.0, 1e-12);
  EXPECT_NEAR(FresnelDielectric(0.0, 1.33), 1.0, 1e-12);
  EXPECT_GT(FresnelDielectric(1e-4, 1.5), 0.999);
}

TEST(FresnelTest, IndexOneHasNoReflection) {
  for (double c : {0.0, 0.3, 1.0}) EXPECT_EQ(FresnelDielectric(c, 1.0), 0.0);
}

// Hand-computed from Snell's law and the Rs, Rp formulas (eta = 1.5):
//   30 deg: cos_t = 0.942809, Rs = 0.057796, Rp = 0.025249, R = 0.041523
//   45 deg: cos_t = 0.881917, Rs = 0.092013, Rp = 0.008466, R = 0.050240
//   60 deg: cos_t = 0.816497, Rs = 0.176571, Rp = 0.001802, R = 0.089187
//   80 deg: cos_t = 0.754293, Rs = 0.538595, Rp = 0.236814, R = 0.387704
TEST(FresnelTest, TabulatedValuesForGlass) {
  EXPECT_NEAR(FresnelDielectric(std::cos(30 * kDegree), 1.5), 0.041523, 2e-6);
  EXPECT_NEAR(FresnelDielectric(std::cos(45 * kDegree), 1.5), 0.050240, 2e-6);
  EXPECT_NEAR(FresnelDielectric(std::cos(60 * kDegree), 1.5), 0.089187, 2e-6);
  EXPECT_NEAR(FresnelDielectric(std::cos(80 * kDegree), 1.5), 0.387704, 2e-6);
}

TEST(FresnelTest, TabulatedValuesForEnamel) {
  // eta = 1.631: 30 deg Rs = 0.080560, Rp = 0.037957; 60 deg Rs = 0.219656, Rp = 0.000368
  // (60 deg is close to Brewster's angle atan(1.631) = 58.5 deg, where Rp vanishes).
  EXPECT_NEAR(FresnelDielectric(std::cos(30 * kDegree), 1.631), 0.059259, 2e-6);
  EXPECT_NEAR(FresnelDielectric(std::cos(60 * kDegree), 1.631), 0.110012, 2e-6);
}

TEST(FresnelTest, MonotoneInAngleAndIndex) {
  double previous = 2.0;
  for (int i = 0; i <= 1000; ++i) {
    const double r = FresnelDielectric(i / 1000.0, 1.631);
    EXPECT_LE(r, previous);  // reflectance falls as incidence approaches the normal
    EXPECT_GE(r, 0.0);
    previous = r;
  }
  EXPECT_LT(FresnelDielectric(0.7, 1.33), FresnelDielectric(0.7, 1.631));
}

TEST(FresnelTest, ClampsCosineOutsideRange) {
  EXPECT_EQ(FresnelDielectric(1.0 + 1e-12, 1.631), FresnelDielectric(1.0, 1.631));
  EXPECT_EQ(FresnelDielectric(-1e-12, 1.631), FresnelDielectric(0.0, 1.631));
}

}  // namespace
}  // namespace ivory
