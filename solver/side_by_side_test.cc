#include "solver/side_by_side.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "tests/test_util.h"

namespace ivory {
namespace {

constexpr int kW = 10;
constexpr int kH = 10;

// Pixel (x, y) has brightness 0.01 (1 + x + 10 y): 100 distinct values, the 99th percentile is
// the 99th value, 0.99.
Image Photo() {
  Image img(kW, kH, 3);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const float v = 0.01f * (1 + x + kW * y);
      img.at(x, y, 0) = v;
      img.at(x, y, 1) = 0.5f * v;
      img.at(x, y, 2) = 0.25f * v;
    }
  }
  return img;
}

std::vector<Rgb> AsFit(const Image& img) {
  std::vector<Rgb> fit;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      fit.emplace_back(img.at(x, y, 0), img.at(x, y, 1), img.at(x, y, 2));
    }
  }
  return fit;
}

Rgb At(const Image& img, int x, int y) {
  return Rgb(img.at(x, y, 0), img.at(x, y, 1), img.at(x, y, 2));
}

// Where panel `p` (0 photo, 1 fit, 2 difference) shows source pixel (x, y), upscale u.
Rgb Panel(const Image& pic, int p, int x, int y, int u, int dx = 0, int dy = 0) {
  return At(pic, p * (kW * u + kSideBySideSeparator) + x * u + dx, y * u + dy);
}

// RenderSideBySide encodes through OpenImageIO's built-in sRGB curve, a fast approximation within
// 7.4e-6 of LinearToSrgb (measured over every 16-bit code), far inside an 8-bit step (3.9e-3).
constexpr double kSrgbTolerance = 1e-5;

void ExpectColor(const Rgb& actual, const Rgb& expected, double tol, const std::string& what) {
  EXPECT_LE((actual - expected).abs().maxCoeff(), tol)
      << what << ": (" << actual.transpose() << ") vs (" << expected.transpose() << ")";
}

TEST(SideBySideTest, PercentileIsNearestRank) {
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);
  EXPECT_EQ(Percentile(v, 0.99), 99.0);
  EXPECT_EQ(Percentile(v, 0.5), 50.0);
  EXPECT_EQ(Percentile(v, 1.0), 100.0);
  EXPECT_EQ(Percentile(v, 0.0), 1.0);
  v.push_back(std::numeric_limits<double>::quiet_NaN());
  v.push_back(std::numeric_limits<double>::infinity());
  EXPECT_EQ(Percentile(v, 0.99), 99.0);
  EXPECT_EQ(Percentile({}, 0.99), 0.0);
}

TEST(SideBySideTest, PngSizeIsThreePanelsAndSeparators) {
  TempDir dir("side_by_side");
  const Image photo = Photo();
  std::string error;
  const std::string path = dir / "fit.png";
  ASSERT_TRUE(WriteSideBySide(path, photo, AsFit(photo), Image(), 3, &error)) << error;
  Image png;
  ASSERT_TRUE(ReadImageRaw(path, &png, &error)) << error;
  EXPECT_EQ(png.width, 3 * kW * 3 + 2 * kSideBySideSeparator);
  EXPECT_EQ(png.height, kH * 3);
  EXPECT_EQ(png.channels, 3);
  // The separators are neither photo nor difference white.
  for (int y = 0; y < png.height; ++y) {
    ExpectColor(At(png, kW * 3, y), Rgb::Constant(0.1), 0.5 / 255 + 1e-6, "separator");
    ExpectColor(At(png, 2 * kW * 3 + kSideBySideSeparator + 1, y), Rgb::Constant(0.1),
                0.5 / 255 + 1e-6, "separator");
  }
  // What was written is what was rendered, to 8 bits.
  Image pic;
  ASSERT_TRUE(RenderSideBySide(photo, AsFit(photo), Image(), {3}, &pic, &error)) << error;
  ASSERT_EQ(pic.pixels.size(), png.pixels.size());
  for (size_t i = 0; i < pic.pixels.size(); ++i) {
    ASSERT_NEAR(png.pixels[i], pic.pixels[i], 0.5 / 255 + 1e-6) << i;
  }
}

TEST(SideBySideTest, SameExposureForPhotoAndFitFromValidPixels) {
  Image photo = Photo();
  Image mask(kW, kH, 1);
  for (float& m : mask.pixels) m = 1.f;
  // Masked-out highlights (5 of 100 pixels) must not change the exposure.
  for (int x = 0; x < 5; ++x) {
    photo.at(x, 0, 0) = 1000.f;
    mask.at(x, 0, 0) = 0.f;
  }
  std::vector<Rgb> fit = AsFit(photo);
  fit[size_t(2) * kW + 3] *= 2.0;  // one pixel of the fit differs
  Image pic;
  std::string error;
  const int u = 2;
  ASSERT_TRUE(RenderSideBySide(photo, fit, mask, {u}, &pic, &error)) << error;
  // Valid brightnesses are 0.06 .. 1.00 (95 values); nearest rank ceil(0.99 * 95) = 95: 1.00.
  const double exposure = 1.0;
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      Rgb expected;
      for (int c = 0; c < 3; ++c) {
        expected[c] = LinearToSrgb(std::min(1.f, photo.at(x, y, c) * float(exposure)));
      }
      for (int d = 0; d < u; ++d) {
        ExpectColor(Panel(pic, 0, x, y, u, d, 1 - d), expected, kSrgbTolerance, "photo");
      }
      if (x == 3 && y == 2) continue;
      ExpectColor(Panel(pic, 1, x, y, u), Panel(pic, 0, x, y, u), 0, "fit equals photo");
    }
  }
  // The differing pixel is shown with the photo's exposure too.
  const size_t i = size_t(2) * kW + 3;
  Rgb expected;
  for (int c = 0; c < 3; ++c) expected[c] = LinearToSrgb(std::min(1.0, fit[i][c]));
  ExpectColor(Panel(pic, 1, 3, 2, u), expected, kSrgbTolerance, "changed fit pixel");

  // Without the mask the highlights are valid: 5 of 100 pixels reach past the 99th percentile,
  // which becomes 1000.
  ASSERT_TRUE(RenderSideBySide(photo, fit, Image(), {1}, &pic, &error)) << error;
  ExpectColor(Panel(pic, 0, 9, 9, 1),
              Rgb(LinearToSrgb(1e-3f), LinearToSrgb(0.5e-3f), LinearToSrgb(0.25e-3f)),
              kSrgbTolerance, "exposure from all pixels");
  // An explicit exposure wins.
  SideBySideOptions options;
  options.exposure = 0.5;
  ASSERT_TRUE(RenderSideBySide(photo, fit, Image(), options, &pic, &error)) << error;
  ExpectColor(Panel(pic, 0, 9, 9, 1),
              Rgb(LinearToSrgb(0.5f), LinearToSrgb(0.25f), LinearToSrgb(0.125f)), kSrgbTolerance,
              "explicit exposure");
}

TEST(SideBySideTest, DifferenceColours) {
  const Image photo = Photo();
  Image mask(kW, kH, 1);
  for (float& m : mask.pixels) m = 1.f;
  for (int x = 0; x < kW; ++x) mask.at(x, kH - 1, 0) = 0.f;  // bottom row masked out
  std::vector<Rgb> fit = AsFit(photo);
  // Top row brighter by 0.1 (each channel), second row darker by 0.1, the rest exact.
  for (int x = 0; x < kW; ++x) {
    fit[x] += 0.1;
    fit[kW + x] -= 0.1;
    fit[size_t(kH - 1) * kW + x] += 5.0;  // masked: must not set the scale
  }
  Image pic;
  std::string error;
  ASSERT_TRUE(RenderSideBySide(photo, fit, mask, {1}, &pic, &error)) << error;
  // |diff| over the 90 valid pixels: 20 of 0.1, 70 of 0: the 99th percentile is 0.1.
  for (int x = 0; x < kW; ++x) {
    const Rgb red = Panel(pic, 2, x, 0, 1);
    ExpectColor(red, DifferenceColor(1.0), 1e-6, "positive");
    EXPECT_GT(red[0], red[1] + 0.3);
    EXPECT_GT(red[0], red[2] + 0.3);
    const Rgb blue = Panel(pic, 2, x, 1, 1);
    ExpectColor(blue, DifferenceColor(-1.0), 1e-6, "negative");
    EXPECT_GT(blue[2], blue[0] + 0.3);
    EXPECT_GT(blue[2], blue[1] + 0.1);
    for (int y = 2; y < kH - 1; ++y) {
      ExpectColor(Panel(pic, 2, x, y, 1), Rgb::Constant(1.0), 1e-6, "exact fit is white");
    }
    const Rgb grey = Panel(pic, 2, x, kH - 1, 1);
    ExpectColor(grey, InvalidDifferenceColor(), 1e-6, "masked");
    EXPECT_NEAR(grey[0], grey[1], 1e-6);
    EXPECT_NEAR(grey[1], grey[2], 1e-6);
  }
  // Half the scale: half way from white to red and to blue.
  SideBySideOptions options;
  options.difference_scale = 0.2;
  ASSERT_TRUE(RenderSideBySide(photo, fit, mask, options, &pic, &error)) << error;
  ExpectColor(Panel(pic, 2, 4, 0, 1), 0.5 * (DifferenceColor(1.0) + Rgb::Constant(1.0)), 1e-6,
              "half red");
  ExpectColor(Panel(pic, 2, 4, 1, 1), 0.5 * (DifferenceColor(-1.0) + Rgb::Constant(1.0)), 1e-6,
              "half blue");
  // A NaN in the fit stands out and does not break the scale.
  fit[size_t(5) * kW + 5] = Rgb::Constant(std::numeric_limits<double>::quiet_NaN());
  ASSERT_TRUE(RenderSideBySide(photo, fit, mask, {1}, &pic, &error)) << error;
  ExpectColor(Panel(pic, 2, 5, 5, 1), NonFiniteDifferenceColor(), 1e-6, "nan");
  ExpectColor(Panel(pic, 2, 3, 0, 1), DifferenceColor(1.0), 1e-6, "positive with a nan");
}

TEST(SideBySideTest, WidePanelsAreLabelledAtTheTop) {
  // 40x20 pixels: panels 40 wide at upscale 1 (unlabelled), 120 wide at upscale 3 (labelled).
  const int w = 40, h = 20, u = 3;
  Image photo(w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) photo.at(x, y, c) = 0.1f + 0.01f * ((x + 2 * y + c) % 30);
    }
  }
  std::vector<Rgb> fit = AsFit(photo);
  for (Rgb& p : fit) p *= 1.1;
  Image small, large;
  std::string error;
  ASSERT_TRUE(RenderSideBySide(photo, fit, Image(), {1}, &small, &error)) << error;
  ASSERT_TRUE(RenderSideBySide(photo, fit, Image(), {u}, &large, &error)) << error;
  const int panel = w * u;
  ASSERT_EQ(large.width, 3 * panel + 2 * kSideBySideSeparator);
  // Every pixel is its upscale-1 pixel (nearest neighbour), except where a label is drawn: in
  // the top rows of each panel, at least 20 pixels of each ("photo", "fit", "difference").
  const int label_rows = 36;
  int labelled[3] = {0, 0, 0};
  for (int y = 0; y < large.height; ++y) {
    for (int x = 0; x < large.width; ++x) {
      const int p = x / (panel + kSideBySideSeparator);
      const int px = x - p * (panel + kSideBySideSeparator);
      if (px >= panel) continue;  // separator
      const Rgb expected = At(small, p * (w + kSideBySideSeparator) + px / u, y / u);
      if ((At(large, x, y) - expected).abs().maxCoeff() == 0) continue;
      ASSERT_LT(y, label_rows) << "panel " << p << " pixel " << px << "," << y;
      ++labelled[p];
    }
  }
  for (int p = 0; p < 3; ++p) EXPECT_GT(labelled[p], 20) << "panel " << p;
}

TEST(SideBySideTest, Errors) {
  TempDir dir("side_by_side");
  const Image photo = Photo();
  std::string error;
  std::vector<Rgb> short_fit = AsFit(photo);
  short_fit.pop_back();
  EXPECT_FALSE(WriteSideBySide(dir / "a.png", photo, short_fit, Image(), 1, &error));
  EXPECT_NE(error.find("a.png"), std::string::npos) << error;
  EXPECT_NE(error.find("99"), std::string::npos) << error;
  EXPECT_FALSE(
      WriteSideBySide(dir / "b.png", photo, AsFit(photo), Image(kW, kH + 1, 1), 1, &error));
  EXPECT_NE(error.find("mask"), std::string::npos) << error;
  EXPECT_FALSE(WriteSideBySide(dir / "c.png", photo, AsFit(photo), Image(), 0, &error));
  EXPECT_NE(error.find("upscale"), std::string::npos) << error;
  const std::string unwritable = dir / "no/such/dir/d.png";
  EXPECT_FALSE(WriteSideBySide(unwritable, photo, AsFit(photo), Image(), 1, &error));
  EXPECT_NE(error.find(unwritable), std::string::npos) << error;
}

}  // namespace
}  // namespace ivory
