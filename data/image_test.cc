#include "data/image.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>

#include "tests/test_util.h"

namespace ivory {
namespace {

// The IEC 61966-2-1 curve in double, independent of the float code under test.
double SrgbToLinearRef(double v) {
  return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

int CountFiles(const std::string& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

TEST(ImageTest, SrgbCurveKnownValues) {
  EXPECT_EQ(SrgbToLinear(0.f), 0.f);
  EXPECT_EQ(SrgbToLinear(1.f), 1.f);
  EXPECT_EQ(LinearToSrgb(0.f), 0.f);
  EXPECT_EQ(LinearToSrgb(1.f), 1.f);
  EXPECT_NEAR(SrgbToLinear(0.5f), 0.21404114048223255, 1e-7);
  EXPECT_NEAR(LinearToSrgb(0.5f), 0.7353569830524495, 1e-7);
  // Linear segment below the knee.
  EXPECT_NEAR(SrgbToLinear(0.02f), 0.02 / 12.92, 1e-9);
  EXPECT_NEAR(LinearToSrgb(0.001f), 0.01292, 1e-9);
  // The two pieces meet (to the precision of the standard's constants).
  EXPECT_NEAR(SrgbToLinear(0.04045f + 1e-6f), SrgbToLinear(0.04045f - 1e-6f), 1e-6);
}

TEST(ImageTest, SrgbCurveRoundTrips) {
  for (int i = 0; i <= 1000; ++i) {
    const float x = i / 1000.f;
    EXPECT_NEAR(LinearToSrgb(SrgbToLinear(x)), x, 2e-7) << x;
    EXPECT_NEAR(SrgbToLinear(LinearToSrgb(x)), x, 3e-7) << x;
    EXPECT_NEAR(SrgbToLinear(x), SrgbToLinearRef(x), 1e-7) << x;
  }
  // Every 8- and 16-bit code survives decode + encode + quantisation exactly.
  for (int k = 0; k <= 255; ++k) {
    EXPECT_EQ(std::lround(LinearToSrgb(SrgbToLinear(k / 255.f)) * 255.f), k);
  }
  for (int k = 0; k <= 65535; ++k) {
    ASSERT_EQ(std::lround(LinearToSrgb(SrgbToLinear(k / 65535.f)) * 65535.f), k);
  }
}

TEST(ImageTest, ExrRoundTripIsExact) {
  TempDir dir;
  for (int channels : {1, 3, 4}) {
    Image image(7, 5, channels);
    const float special[] = {-3.5f, 1e30f, -1e-30f, 65504.f * 4, 3.14159265f, 0.f, 1e-40f};
    for (size_t i = 0; i < image.pixels.size(); ++i) {
      image.pixels[i] = i < 7 ? special[i] : std::sin(0.37f * i) * std::pow(10.f, i % 9 - 4.f);
    }
    const std::string path = dir / "image.exr";
    std::string error;
    ASSERT_TRUE(WriteExr(path, image, &error)) << error;
    Image back;
    ASSERT_TRUE(ReadImage(path, &back, &error)) << error;
    ASSERT_EQ(back.width, 7);
    ASSERT_EQ(back.height, 5);
    ASSERT_EQ(back.channels, channels);
    for (size_t i = 0; i < image.pixels.size(); ++i) {
      EXPECT_EQ(back.pixels[i], image.pixels[i]) << "channels " << channels << " value " << i;
    }
    // The file is a float EXR with the documented channel names.
    auto in = OIIO::ImageInput::open(path);
    ASSERT_TRUE(in);
    EXPECT_EQ(in->spec().format, OIIO::TypeDesc::FLOAT);
    EXPECT_EQ(in->spec().channelnames[0], channels == 1 ? "Y" : "R");
    if (channels == 4) {
      EXPECT_EQ(in->spec().channelnames[3], "A");
    }
    in->close();
    EXPECT_EQ(CountFiles(dir.path()), 1) << "temporary file left behind";
  }
}

TEST(ImageTest, Png8BitWithinQuantisation) {
  TempDir dir;
  Image image(16, 16, 3);
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    image.pixels[i] = -0.1f + 1.3f * i / image.pixels.size();  // includes < 0 and > 1
  }
  const std::string path = dir / "image.png";
  std::string error;
  ASSERT_TRUE(WritePng(path, image, &error)) << error;
  Image back;
  ASSERT_TRUE(ReadImage(path, &back, &error)) << error;
  ASSERT_EQ(back.channels, 3);
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    const float v = std::clamp(image.pixels[i], 0.f, 1.f);
    // Quantisation is in the sRGB domain: at most half a code step there.
    EXPECT_LE(std::abs(LinearToSrgb(back.pixels[i]) - LinearToSrgb(v)), 0.5f / 255.f + 1e-6f) << v;
    // And in linear terms, at most the curve's slope times half a step.
    const double s = LinearToSrgb(v);
    const double bound = std::max(std::abs(SrgbToLinearRef(std::min(1.0, s + 0.5 / 255)) - v),
                                  std::abs(v - SrgbToLinearRef(std::max(0.0, s - 0.5 / 255))));
    EXPECT_LE(std::abs(back.pixels[i] - v), bound + 1e-6) << v;
  }
  // Exposure scales before clamping.
  ASSERT_TRUE(WritePng(path, image, &error, 2.f)) << error;
  ASSERT_TRUE(ReadImage(path, &back, &error)) << error;
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    const float v = std::clamp(2.f * image.pixels[i], 0.f, 1.f);
    EXPECT_LE(std::abs(LinearToSrgb(back.pixels[i]) - LinearToSrgb(v)), 0.5f / 255.f + 1e-6f);
  }
  EXPECT_EQ(CountFiles(dir.path()), 1) << "temporary file left behind";
}

TEST(ImageTest, PngAlphaIsNotSrgbEncoded) {
  TempDir dir;
  Image image(4, 1, 4);
  for (int x = 0; x < 4; ++x) {
    for (int c = 0; c < 3; ++c) image.at(x, 0, c) = 0.25f * x;
    image.at(x, 0, 3) = x / 3.f;
  }
  const std::string path = dir / "rgba.png";
  std::string error;
  ASSERT_TRUE(WritePng(path, image, &error, 4.f)) << error;  // exposure does not touch alpha
  Image raw;
  ASSERT_TRUE(ReadImageRaw(path, &raw, &error)) << error;
  Image back;
  ASSERT_TRUE(ReadImage(path, &back, &error)) << error;
  for (int x = 0; x < 4; ++x) {
    EXPECT_NEAR(raw.at(x, 0, 3), std::round(255.f * x / 3.f) / 255.f, 1e-6) << x;
    EXPECT_NEAR(back.at(x, 0, 3), raw.at(x, 0, 3), 1e-7) << "alpha must not be linearised";
    // Colour: exposure 4 then clamp, sRGB-encoded in the file.
    const float v = std::min(1.f, x * 1.f);
    EXPECT_NEAR(raw.at(x, 0, 0), std::round(255.f * LinearToSrgb(v)) / 255.f, 1e-6) << x;
  }
}

TEST(ImageTest, Png16BitIsLinearised) {
  TempDir dir;
  const std::string path = dir / "photo16.png";
  const int w = 6, h = 2;
  std::vector<uint16_t> codes(w * h * 3);
  for (size_t i = 0; i < codes.size(); ++i) {
    codes[i] = static_cast<uint16_t>((i * 65535 * 7 / (codes.size() - 1)) % 65536);
  }
  codes[0] = 0;
  codes[1] = 65535;
  codes[2] = 1000;  // below the knee: linear segment
  {
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out);
    OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::UINT16);
    ASSERT_TRUE(out->open(path, spec)) << out->geterror();
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT16, codes.data())) << out->geterror();
    ASSERT_TRUE(out->close());
  }
  Image image;
  std::string error;
  ASSERT_TRUE(ReadImage(path, &image, &error)) << error;
  ASSERT_EQ(image.width, w);
  ASSERT_EQ(image.height, h);
  ASSERT_EQ(image.channels, 3);
  for (size_t i = 0; i < codes.size(); ++i) {
    const double expected = SrgbToLinearRef(codes[i] / 65535.0);
    EXPECT_NEAR(image.pixels[i], expected, 1e-7 + 1e-6 * expected) << "code " << codes[i];
  }
}

TEST(ImageTest, MaskPngRoundTrip) {
  TempDir dir;
  Image mask(256, 2, 1);
  for (int x = 0; x < 256; ++x) {
    mask.at(x, 0, 0) = x / 255.f;
    mask.at(x, 1, 0) = x % 2 ? 1.5f : -0.5f;  // clamped
  }
  const std::string path = dir / "mask.png";
  std::string error;
  ASSERT_TRUE(WriteMaskPng(path, mask, &error)) << error;
  Image raw;
  ASSERT_TRUE(ReadImageRaw(path, &raw, &error)) << error;
  ASSERT_EQ(raw.channels, 1);
  Image decoded;
  ASSERT_TRUE(ReadImage(path, &decoded, &error)) << error;
  for (int x = 0; x < 256; ++x) {
    EXPECT_NEAR(raw.at(x, 0, 0), x / 255.f, 1e-7) << x;  // written as is, no sRGB encoding
    EXPECT_EQ(raw.at(x, 1, 0), x % 2 ? 1.f : 0.f) << x;
    // Through the photo reader a mask keeps zero and nonzero apart.
    EXPECT_EQ(decoded.at(x, 0, 0) == 0.f, x == 0) << x;
  }
  // Four channels, the last one zero: the first three must not be divided by it.
  Image rgba(3, 1, 4);
  for (int x = 0; x < 3; ++x) {
    for (int c = 0; c < 3; ++c) rgba.at(x, 0, c) = (x + c) / 4.f;
  }
  ASSERT_TRUE(WriteMaskPng(path, rgba, &error)) << error;
  ASSERT_TRUE(ReadImageRaw(path, &raw, &error)) << error;
  ASSERT_EQ(raw.channels, 4);
  for (int x = 0; x < 3; ++x) {
    for (int c = 0; c < 4; ++c) {
      EXPECT_NEAR(raw.at(x, 0, c), std::round(255.f * rgba.at(x, 0, c)) / 255.f, 1e-7);
    }
  }
}

TEST(ImageTest, ErrorsNameTheFile) {
  TempDir dir;
  Image image;
  std::string error;
  const std::string missing = dir / "missing.exr";
  EXPECT_FALSE(ReadImage(missing, &image, &error));
  EXPECT_NE(error.find(missing), std::string::npos) << error;

  const std::string garbage = dir / "garbage.png";
  {
    std::ofstream out(garbage);
    out << "this is not a png";
  }
  EXPECT_FALSE(ReadImage(garbage, &image, &error));
  EXPECT_NE(error.find(garbage), std::string::npos) << error;

  Image ok(2, 2, 3);
  const std::string nowhere = dir / "no/such/dir/out.exr";
  EXPECT_FALSE(WriteExr(nowhere, ok, &error));
  EXPECT_NE(error.find(nowhere), std::string::npos) << error;
  EXPECT_FALSE(WritePng(dir / "no/such/dir/out.png", ok, &error));
  EXPECT_NE(error.find("out.png"), std::string::npos) << error;

  Image broken(2, 2, 3);
  broken.pixels.pop_back();
  EXPECT_FALSE(WriteExr(dir / "broken.exr", broken, &error));
  EXPECT_NE(error.find("broken.exr"), std::string::npos) << error;
  EXPECT_FALSE(WritePng(dir / "five.png", Image(2, 2, 5), &error));
  EXPECT_NE(error.find("five.png"), std::string::npos) << error;
  EXPECT_EQ(CountFiles(dir.path()), 1);  // only garbage.png
}

}  // namespace
}  // namespace ivory
