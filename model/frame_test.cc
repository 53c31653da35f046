#include "model/frame.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

namespace ivory {
namespace {

std::vector<Eigen::Vector3d> TestAxes() {
  std::vector<Eigen::Vector3d> axes = {
      {0, 0, 1},
      {0, 0, -1},
      {1, 0, 0},
      {0, 1, 0},
      {-1, 0, 0},
      {0, -1, 0},
      // Near the poles and the z = 0 sign switch, where naive constructions lose precision.
      Eigen::Vector3d(1e-9, 2e-9, 1).normalized(),
      Eigen::Vector3d(1e-9, -2e-9, -1).normalized(),
      Eigen::Vector3d(0.6, 0.8, 1e-12).normalized(),
      Eigen::Vector3d(0.6, 0.8, -1e-12).normalized()};
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  for (int i = 0; i < 100; ++i) {
    axes.push_back(Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized());
  }
  return axes;
}

TEST(FrameTest, BasisIsOrthonormalAndRightHanded) {
  for (const Eigen::Vector3d& n : TestAxes()) {
    Eigen::Vector3d t, b;
    BuildOrthonormalBasis(n, &t, &b);
    EXPECT_NEAR(t.norm(), 1.0, 1e-12);
    EXPECT_NEAR(b.norm(), 1.0, 1e-12);
    EXPECT_NEAR(t.dot(b), 0.0, 1e-12);
    EXPECT_NEAR(t.dot(n), 0.0, 1e-12);
    EXPECT_NEAR(b.dot(n), 0.0, 1e-12);
    EXPECT_LT((t.cross(b) - n).norm(), 1e-12) << n.transpose();
  }
}

TEST(FrameTest, DirectionAroundHasRequestedCosineAndAzimuth) {
  for (const Eigen::Vector3d& axis : TestAxes()) {
    Eigen::Vector3d t, b;
    BuildOrthonormalBasis(axis, &t, &b);
    for (double mu : {-1.0, -0.7, -0.1, 0.0, 0.3, 0.95, 1.0}) {
      for (double phi : {0.0, 0.4, 2.0, 4.5, 6.2}) {
        const Eigen::Vector3d d = DirectionAround(axis, mu, phi);
        EXPECT_NEAR(d.norm(), 1.0, 1e-12);
        EXPECT_NEAR(d.dot(axis), mu, 1e-12);
        const double s = std::sqrt(1.0 - mu * mu);
        EXPECT_NEAR(d.dot(t), s * std::cos(phi), 1e-12);
        EXPECT_NEAR(d.dot(b), s * std::sin(phi), 1e-12);
      }
    }
  }
}

TEST(FrameTest, DirectionAroundClampsRoundOff) {
  const Eigen::Vector3d axis(0, 1, 0);
  const Eigen::Vector3d d = DirectionAround(axis, 1.0 + 1e-15, 1.0);
  EXPECT_TRUE(d.allFinite());
  EXPECT_NEAR(d.dot(axis), 1.0, 1e-15);
}

}  // namespace
}  // namespace ivory
