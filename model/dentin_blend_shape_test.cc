#include "model/dentin_blend_shape.h"

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

namespace ivory {
namespace {

std::vector<Eigen::Vector3d> RandomPositions(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  std::vector<Eigen::Vector3d> p(n);
  for (auto& v : p) v = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return p;
}

class DentinBlendShapeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = RandomPositions(50, 1);
    modes_ = {RandomPositions(50, 2), RandomPositions(50, 3), RandomPositions(50, 4)};
    std::string error;
    ASSERT_TRUE(shape_.Init(base_, modes_, &error)) << error;
  }
  std::vector<Eigen::Vector3d> base_;
  std::vector<std::vector<Eigen::Vector3d>> modes_;
  DentinBlendShape shape_;
};

TEST_F(DentinBlendShapeTest, Counts) {
  EXPECT_EQ(shape_.num_vertices(), 50);
  EXPECT_EQ(shape_.num_modes(), 3);
}

TEST_F(DentinBlendShapeTest, DeltasAreModeMinusBase) {
  for (int k = 0; k < 3; ++k) {
    for (int i = 0; i < 50; ++i) {
      EXPECT_LT((shape_.delta(k, i) - (modes_[k][i] - base_[i])).norm(), 1e-14);
    }
  }
}

TEST_F(DentinBlendShapeTest, ZeroWeightsGiveBase) {
  std::vector<Eigen::Vector3d> p;
  shape_.Deform(Eigen::Vector3d::Zero(), &p);
  ASSERT_EQ(p.size(), base_.size());
  for (size_t i = 0; i < p.size(); ++i) EXPECT_EQ(p[i], base_[i]);
}

TEST_F(DentinBlendShapeTest, UnitWeightGivesMode) {
  std::vector<Eigen::Vector3d> p;
  for (int k = 0; k < 3; ++k) {
    shape_.Deform(Eigen::Vector3d::Unit(k), &p);
    for (size_t i = 0; i < p.size(); ++i) EXPECT_LT((p[i] - modes_[k][i]).norm(), 1e-13);
  }
}

TEST_F(DentinBlendShapeTest, LinearInWeights) {
  const Eigen::Vector3d a(0.3, -1.2, 0.7), b(-0.5, 0.25, 2.0);
  const double s = 0.37;
  std::vector<Eigen::Vector3d> pa, pb, pc, p0;
  shape_.Deform(a, &pa);
  shape_.Deform(b, &pb);
  shape_.Deform(s * a + (1.0 - s) * b, &pc);
  shape_.Deform(Eigen::Vector3d::Zero(), &p0);
  for (size_t i = 0; i < pa.size(); ++i) {
    // Affine in c: D(s a + (1 - s) b) = s D(a) + (1 - s) D(b).
    EXPECT_LT((pc[i] - (s * pa[i] + (1.0 - s) * pb[i])).norm(), 1e-12);
    // And D(a) - B0 = sum_k a_k dBk.
    Eigen::Vector3d expected = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) expected += a[k] * shape_.delta(k, static_cast<int>(i));
    EXPECT_LT((pa[i] - p0[i] - expected).norm(), 1e-12);
  }
}

TEST(DentinBlendShapeInitTest, RejectsMismatchedCounts) {
  DentinBlendShape shape;
  std::string error;
  const auto base = RandomPositions(10, 1);
  EXPECT_FALSE(shape.Init(base, {RandomPositions(10, 2), RandomPositions(9, 3)}, &error));
  EXPECT_NE(error.find("mode 1"), std::string::npos) << error;
  EXPECT_NE(error.find("9"), std::string::npos) << error;
  EXPECT_NE(error.find("10"), std::string::npos) << error;
  EXPECT_EQ(shape.num_vertices(), 0);  // unchanged on failure
}

TEST(DentinBlendShapeInitTest, RejectsEmptyBaseAndTooManyModes) {
  DentinBlendShape shape;
  std::string error;
  EXPECT_FALSE(shape.Init({}, {}, &error));
  EXPECT_FALSE(error.empty());
  error.clear();
  const auto base = RandomPositions(4, 1);
  EXPECT_FALSE(shape.Init(base, std::vector<std::vector<Eigen::Vector3d>>(4, base), &error));
  EXPECT_NE(error.find("4 modes"), std::string::npos) << error;
}

TEST(DentinBlendShapeInitTest, FewerModesIgnoreExtraWeights) {
  DentinBlendShape shape;
  std::string error;
  const auto base = RandomPositions(6, 1);
  const auto mode = RandomPositions(6, 2);
  ASSERT_TRUE(shape.Init(base, {mode}, &error)) << error;
  EXPECT_EQ(shape.num_modes(), 1);
  std::vector<Eigen::Vector3d> p;
  shape.Deform(Eigen::Vector3d(1.0, 5.0, -7.0), &p);
  for (size_t i = 0; i < p.size(); ++i) EXPECT_LT((p[i] - mode[i]).norm(), 1e-13);
}

}  // namespace
}  // namespace ivory
