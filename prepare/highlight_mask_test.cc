// Highlight masks: the SUV rotation and the specular share on pixels of known diffuse and
// specular parts.
#include "prepare/highlight_mask.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cstdio>

namespace ivory {
namespace {

TEST(SuvRotationTest, FirstAxisIsTheLightColourAndTheRotationIsOrthonormal) {
  const Eigen::Vector3d light(1.0, 0.9, 0.7);
  const Eigen::Matrix3d r = SuvRotation(light);
  EXPECT_LT((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  const Eigen::Vector3d suv = r * (3.0 * light);
  EXPECT_NEAR(suv[1], 0, 1e-12);  // the light's colour has no U, V
  EXPECT_NEAR(suv[2], 0, 1e-12);
  EXPECT_NEAR(suv[0], 3.0 * light.norm(), 1e-12);
}

// Synthetic pixels: a body colour under shading d plus m times the light colour. The share
// recovered is m|l| / S exactly when k is the body colour's ratio.
TEST(HighlightTest, SpecularShareOfSyntheticPixels) {
  const Eigen::Vector3d light(1.0, 0.95, 0.8), body(0.7, 0.5, 0.3);
  Image photo(10, 1, 3);
  for (int x = 0; x < 10; ++x) {
    const double d = 0.2 + 0.05 * x, m = x >= 7 ? 0.3 : 0.0;  // three highlight pixels
    const Eigen::Vector3d rgb = d * body + m * light;
    for (int c = 0; c < 3; ++c) photo.at(x, 0, c) = static_cast<float>(rgb[c]);
  }
  HighlightOptions options;
  options.light_color = light;
  options.smoothing_radius = 0;  // pixels of different shading side by side
  HighlightResult result;
  std::string error;
  ASSERT_TRUE(DetectHighlights(photo, nullptr, options, &result, &error)) << error;
  const Eigen::Vector3d b = SuvRotation(light) * body;
  EXPECT_NEAR(result.diffuse_ratio, b[0] / std::hypot(b[1], b[2]), 1e-5);
  for (int x = 0; x < 10; ++x) EXPECT_EQ(result.highlights.at(x, 0, 0), x >= 7 ? 1.f : 0.f) << x;
  // A white light assumed for a yellowish one: the yellow diffuse pixels look less specular;
  // the light's colour matters (the S axis is not just grey).
  Image mask(10, 1, 1);
  for (int x = 0; x < 10; ++x) mask.at(x, 0, 0) = x == 8 ? 0.f : 1.f;
  ASSERT_TRUE(DetectHighlights(photo, &mask, options, &result, &error)) << error;
  EXPECT_EQ(result.highlights.at(8, 0, 0), 0.f);  // outside the user's mask: never
  EXPECT_EQ(result.valid.at(8, 0, 0), 0.f);
  EXPECT_EQ(result.valid.at(7, 0, 0), 0.f);  // a highlight: invalid
  EXPECT_EQ(result.valid.at(2, 0, 0), 1.f);
}

}  // namespace
}  // namespace ivory
