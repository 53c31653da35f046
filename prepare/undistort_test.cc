// The undistortion resamples a photo taken through a distorting lens to the ideal pinhole of
// the same K: a pattern rendered through OpenCV's distortion model comes back as the pinhole's
// pattern, and pixels whose source is outside the photo or on an invalid mask pixel are invalid.
#include "prepare/undistort.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace ivory {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kWidth = 96, kHeight = 72;

// The pattern as the ideal pinhole sees it, in ivory pixel coordinates; two channels.
double Pattern(double px, double py, int channel) {
  return channel == 0 ? 0.5 + 0.2 * std::sin(2 * kPi * px / 24) * std::cos(2 * kPi * py / 20)
                      : 0.3 + 0.1 * std::cos(2 * kPi * (px + py) / 30);
}

CalibratedCamera PincushionCamera() {
  CalibratedCamera c;
  c.camera.name = "lens";
  c.camera.width = kWidth;
  c.camera.height = kHeight;
  c.camera.fx = 90;
  c.camera.fy = 92;
  c.camera.cx = 47.3;
  c.camera.cy = 36.6;
  c.distortion.coefficients = {0.12, -0.01, 0.001, -0.0015, 0, 0, 0, 0, 0, 0, 0, 0};
  c.source = "test";
  return c;
}

// OpenCV's model written out again (k1 k2 p1 p2): normalised -> distorted normalised.
Eigen::Vector2d Distort(const CalibratedCamera& c, const Eigen::Vector2d& n) {
  const auto& k = c.distortion.coefficients;
  const double x = n.x(), y = n.y(), r2 = x * x + y * y;
  const double radial = 1 + k[0] * r2 + k[1] * r2 * r2;
  return {x * radial + 2 * k[2] * x * y + k[3] * (r2 + 2 * x * x),
          y * radial + k[2] * (r2 + 2 * y * y) + 2 * k[3] * x * y};
}

Eigen::Vector2d ToNormalised(const Camera& c, double px, double py) {
  return {(px - c.cx) / c.fx, (py - c.cy) / c.fy};
}
Eigen::Vector2d ToPixel(const Camera& c, const Eigen::Vector2d& n) {
  return {c.fx * n.x() + c.cx, c.fy * n.y() + c.cy};
}

// The inverse of Distort by OpenCV's undistortPoints iteration.
Eigen::Vector2d Undistort(const CalibratedCamera& c, const Eigen::Vector2d& d) {
  Eigen::Vector2d n = d;
  for (int it = 0; it < 100; ++it) n += d - Distort(c, n);
  EXPECT_LT((Distort(c, n) - d).norm(), 1e-12);
  return n;
}

// The photo the lens takes: each pixel centre sees the pinhole pattern where it undistorts to.
Image DistortedPhoto(const CalibratedCamera& c) {
  Image photo(kWidth, kHeight, 2);
  for (int j = 0; j < kHeight; ++j) {
    for (int i = 0; i < kWidth; ++i) {
      const Eigen::Vector2d p =
          ToPixel(c.camera, Undistort(c, ToNormalised(c.camera, i + 0.5, j + 0.5)));
      for (int ch = 0; ch < 2; ++ch)
        photo.at(i, j, ch) = static_cast<float>(Pattern(p.x(), p.y(), ch));
    }
  }
  return photo;
}

Eigen::Vector2d SourceOf(const CalibratedCamera& c, int i, int j) {
  return ToPixel(c.camera, Distort(c, ToNormalised(c.camera, i + 0.5, j + 0.5)));
}

TEST(Undistort, RestoresThePinholePatternAndMarksPixelsFromOutsideInvalid) {
  const CalibratedCamera c = PincushionCamera();
  const Image photo = DistortedPhoto(c);
  Image out, valid;
  UndistortReport report;
  std::string error;
  ASSERT_TRUE(UndistortPhoto(photo, nullptr, c, &out, &valid, &report, &error)) << error;
  ASSERT_EQ(out.channels, 2);
  double max_error = 0, max_distorted_error = 0;
  int outside = 0;
  for (int j = 0; j < kHeight; ++j) {
    for (int i = 0; i < kWidth; ++i) {
      const Eigen::Vector2d s = SourceOf(c, i, j);
      const bool inside = s.x() >= 0 && s.x() < kWidth && s.y() >= 0 && s.y() < kHeight;
      outside += inside ? 0 : 1;
      ASSERT_EQ(valid.at(i, j, 0), inside ? 1.f : 0.f) << i << ", " << j;
      if (!inside) continue;
      // Away from the border, where the bilinear taps are the photo's own pixels.
      if (s.x() < 0.5 || s.x() > kWidth - 0.5 || s.y() < 0.5 || s.y() > kHeight - 0.5) continue;
      for (int ch = 0; ch < 2; ++ch) {
        const double truth = Pattern(i + 0.5, j + 0.5, ch);
        max_error = std::max(max_error, std::abs(out.at(i, j, ch) - truth));
        max_distorted_error = std::max(max_distorted_error, std::abs(photo.at(i, j, ch) - truth));
      }
    }
  }
  // Bilinear interpolation of the pattern errs by at most h^2/8 |f''| = 0.0042.
  EXPECT_LT(max_error, 0.005);
  EXPECT_GT(max_distorted_error, 0.05);  // the lens moves the pattern by pixels
  EXPECT_GT(outside, 100);               // pincushion: the corners see beyond the sensor
  EXPECT_EQ(report.outside_pixels, outside);
  EXPECT_EQ(report.valid_pixels, kWidth * kHeight - outside);
  EXPECT_GT(report.max_displacement_px, 2.0);
  std::printf(
      "undistortion: max error %.5f (photo as is: %.3f), %d of %d pixels outside, "
      "largest displacement %.2f px\n",
      max_error, max_distorted_error, outside, kWidth * kHeight, report.max_displacement_px);
}

TEST(Undistort, InvalidSourceMaskPixelsStayInvalid) {
  const CalibratedCamera c = PincushionCamera();
  const Image photo = DistortedPhoto(c);
  Image mask(kWidth, kHeight, 1);
  for (float& v : mask.pixels) v = 1.f;
  for (int j = 30; j < 40; ++j) {
    for (int i = 40; i < 50; ++i) mask.at(i, j, 0) = 0.f;
  }
  Image out, valid;
  UndistortReport report;
  std::string error;
  ASSERT_TRUE(UndistortPhoto(photo, &mask, c, &out, &valid, &report, &error)) << error;
  int in_block = 0;
  for (int j = 0; j < kHeight; ++j) {
    for (int i = 0; i < kWidth; ++i) {
      const Eigen::Vector2d s = SourceOf(c, i, j);
      if (s.x() >= 40 && s.x() < 50 && s.y() >= 30 && s.y() < 40) {
        ++in_block;
        EXPECT_EQ(valid.at(i, j, 0), 0.f) << i << ", " << j;
      }
      // Sources farther than a bilinear tap from the block, inside the photo, stay valid.
      const bool far = s.x() < 38.5 || s.x() > 51.5 || s.y() < 28.5 || s.y() > 41.5;
      if (far && s.x() >= 0 && s.x() < kWidth && s.y() >= 0 && s.y() < kHeight) {
        EXPECT_EQ(valid.at(i, j, 0), 1.f) << i << ", " << j;
      }
    }
  }
  EXPECT_GT(in_block, 50);
  EXPECT_GE(report.masked_pixels, in_block);
}

TEST(Undistort, PixelsBeyondTheFoldOfTheRadialModelAreInvalid) {
  // k1 = -0.5: r (1 - 0.5 r^2) peaks at r = sqrt(2/3); beyond it the model maps rays back
  // inward, onto pixels that belong to smaller radii, so their "source" is inside the photo but
  // wrong.
  CalibratedCamera c = PincushionCamera();
  c.camera.fx = c.camera.fy = 40;  // corners at r = 1.5
  c.distortion.coefficients = {-0.5, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  const double fold = std::sqrt(2.0 / 3.0);
  EXPECT_NEAR(FoldRadius(c.distortion, 2.0), fold, 2e-4);
  EXPECT_EQ(FoldRadius(PincushionCamera().distortion, 2.0),
            std::numeric_limits<double>::infinity());
  Image photo(kWidth, kHeight, 1), out, valid;
  UndistortReport report;
  std::string error;
  ASSERT_TRUE(UndistortPhoto(photo, nullptr, c, &out, &valid, &report, &error)) << error;
  int beyond = 0, beyond_with_source_inside = 0;
  for (int j = 0; j < kHeight; ++j) {
    for (int i = 0; i < kWidth; ++i) {
      const Eigen::Vector2d n = ToNormalised(c.camera, i + 0.5, j + 0.5);
      if (n.norm() < fold + 1e-3) continue;
      ++beyond;
      const Eigen::Vector2d s = SourceOf(c, i, j);
      beyond_with_source_inside +=
          s.x() >= 0 && s.x() < kWidth && s.y() >= 0 && s.y() < kHeight ? 1 : 0;
      EXPECT_EQ(valid.at(i, j, 0), 0.f) << i << ", " << j;
    }
  }
  EXPECT_GT(beyond_with_source_inside, 100);  // what a plain bounds check would let through
  EXPECT_GE(report.folded_pixels, beyond);
}

TEST(Undistort, RefusesAPhotoOfAnotherSize) {
  const CalibratedCamera c = PincushionCamera();
  Image photo(kWidth + 1, kHeight, 3), out, valid;
  UndistortReport report;
  std::string error;
  EXPECT_FALSE(UndistortPhoto(photo, nullptr, c, &out, &valid, &report, &error));
  EXPECT_NE(error.find("97x72"), std::string::npos) << error;
  EXPECT_NE(error.find("96x72"), std::string::npos) << error;
}

}  // namespace
}  // namespace ivory
