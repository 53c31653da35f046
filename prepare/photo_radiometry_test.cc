// Photo radiometry: the colour matrix from a chart, the decoding by colour space, the black
// frame and the saturation mask, on files written through OpenImageIO as a camera would.
#include "prepare/photo_radiometry.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <fstream>
#include <functional>
#include <random>

#include "tests/test_util.h"

namespace ivory {
namespace {

// Writes integer codes (0..2^bits-1) as a 3-channel image tagged with `color_space` ("" none).
void WriteCodes(const std::string& path, int w, int h, int bits, const std::vector<int>& codes,
                const std::string& color_space) {
  OIIO::ImageSpec spec(w, h, 3, bits == 8 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::UINT16);
  if (!color_space.empty()) spec.attribute("oiio:ColorSpace", color_space);
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out && out->open(path, spec)) << OIIO::geterror();
  if (bits == 8) {
    std::vector<unsigned char> b(codes.begin(), codes.end());
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, b.data()));
  } else {
    std::vector<unsigned short> b(codes.begin(), codes.end());
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT16, b.data()));
  }
  ASSERT_TRUE(out->close());
}

TEST(ColorMatrixTest, RecoversAKnownMatrixFromSyntheticPatches) {
  Eigen::Matrix3d truth;
  truth << 1.31, -0.22, 0.05, -0.14, 1.12, 0.09, 0.03, -0.27, 1.48;  // white balance and crosstalk
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.02, 0.9);
  std::normal_distribution<double> noise(0, 2e-4);  // measurement noise of the patch means
  ColorChart chart;
  for (int i = 0; i < 24; ++i) {  // a 24-patch chart
    const Eigen::Vector3d reference(u(rng), u(rng), u(rng));
    Eigen::Vector3d measured = truth.inverse() * reference;
    for (int c = 0; c < 3; ++c) measured[c] += noise(rng);
    chart.measured.push_back(measured);
    chart.reference.push_back(reference);
  }
  Eigen::Matrix3d fitted;
  double rms;
  std::string error;
  ASSERT_TRUE(FitColorMatrix(chart, "chart.csv", &fitted, &rms, &error)) << error;
  EXPECT_LT((fitted - truth).cwiseAbs().maxCoeff(), 1e-3) << fitted;
  EXPECT_LT(rms, 1e-3);
  EXPECT_GT(rms, 0);

  // Three patches are refused, naming the file; so are patches of a single hue.
  ColorChart three = chart;
  three.measured.resize(3);
  three.reference.resize(3);
  EXPECT_FALSE(FitColorMatrix(three, "chart.csv", &fitted, &rms, &error));
  EXPECT_NE(error.find("chart.csv"), std::string::npos) << error;
  EXPECT_NE(error.find("at least 4"), std::string::npos) << error;
  ColorChart grey;
  for (int i = 1; i <= 5; ++i) {
    grey.measured.push_back(Eigen::Vector3d::Constant(0.1 * i));
    grey.reference.push_back(Eigen::Vector3d::Constant(0.1 * i));
  }
  EXPECT_FALSE(FitColorMatrix(grey, "grey.csv", &fitted, &rms, &error));
  EXPECT_NE(error.find("span only 1"), std::string::npos) << error;
}

TEST(ColorMatrixTest, ReadsTheChartCsvAndNamesBadFields) {
  TempDir dir("chart");
  std::ofstream(dir / "chart.csv") << "patch,mr,mg,mb,rr,rg,rb\n"
                                      "dark skin,0.1,0.05,0.04,0.11,0.06,0.05\n"
                                      "# comment\n\n"
                                      "white,0.9,0.9,0.85,0.88,0.9,0.9\n";
  ColorChart chart;
  std::string error;
  ASSERT_TRUE(ReadColorChart(dir / "chart.csv", &chart, &error)) << error;
  ASSERT_EQ(chart.measured.size(), 2u);
  EXPECT_EQ(chart.names[0], "dark skin");
  EXPECT_DOUBLE_EQ(chart.reference[1][0], 0.88);
  std::ofstream(dir / "bad.csv") << "0.1,0.05,0.04,0.11,x,0.05\n";
  EXPECT_FALSE(ReadColorChart(dir / "bad.csv", &chart, &error));
  EXPECT_NE(error.find("bad.csv: line 1: reference_g = \"x\""), std::string::npos) << error;
}

// Codes written through OIIO as 8- and 16-bit sRGB PNGs decode to linear values within one code
// step of the values encoded; the same codes tagged linear (TIFF) are not sRGB-decoded.
TEST(LinearisationTest, SrgbPngsOfEightAndSixteenBitsRoundTrip) {
  TempDir dir("linearise");
  const int w = 64, h = 4;
  for (int bits : {8, 16}) {
    const double full = (1 << bits) - 1;
    std::vector<double> linear;
    std::vector<int> codes;
    for (int i = 0; i < w * h * 3; ++i) {
      const double v = std::pow(double(i) / (w * h * 3 - 1), 2.0);  // dense near black
      linear.push_back(v);
      codes.push_back(static_cast<int>(std::lround(LinearToSrgb(float(v)) * full)));
    }
    const std::string png = dir / ("srgb" + std::to_string(bits) + ".png");
    WriteCodes(png, w, h, bits, codes, "sRGB");
    PhotoCodes photo;
    std::string error;
    ASSERT_TRUE(ReadPhotoCodes(png, &photo, &error)) << error;
    EXPECT_EQ(photo.bits, bits);
    EXPECT_EQ(photo.transfer.kind, Transfer::kSrgb) << photo.transfer.name;
    const Image decoded = LinearRgb(photo);
    double worst_steps = 0;
    for (int i = 0; i < w * h * 3; ++i) {
      const int code = codes[i];
      // One code step in linear terms at this code.
      const double step = SrgbToLinear(float(std::min(full, code + 1.0) / full)) -
                          SrgbToLinear(float(std::max(0.0, code - 1.0) / full));
      const double err = std::abs(decoded.pixels[i] - linear[i]);
      worst_steps = std::max(worst_steps, err / (0.5 * step));
      // Exactly the IEC curve at the stored code.
      EXPECT_NEAR(decoded.pixels[i], SrgbToLinear(float(code / full)), 3e-7)
          << i;  // OIIO: code * (1/full)
    }
    EXPECT_LE(worst_steps, 1.0) << bits << "-bit";
    // The same codes in a PNG tagged linear (gAMA 1): code / full, no curve.
    const std::string linear_png = dir / ("linear" + std::to_string(bits) + ".png");
    WriteCodes(linear_png, w, h, bits, codes, "Linear");
    ASSERT_TRUE(ReadPhotoCodes(linear_png, &photo, &error)) << error;
    EXPECT_EQ(photo.transfer.kind, Transfer::kLinear) << photo.transfer.name;
    EXPECT_NEAR(LinearRgb(photo).pixels[100], codes[100] / full, 1e-6);
    // TIFF keeps no colour-space tag: untagged integers are sRGB unless the caller says linear.
    const std::string tif = dir / ("untagged" + std::to_string(bits) + ".tif");
    WriteCodes(tif, w, h, bits, codes, "");
    ASSERT_TRUE(ReadPhotoCodes(tif, &photo, &error)) << error;
    EXPECT_EQ(photo.transfer.kind, Transfer::kSrgb) << photo.transfer.name;
    ASSERT_TRUE(ReadPhotoCodes(tif, &photo, &error, "linear")) << error;
    EXPECT_EQ(photo.transfer.kind, Transfer::kLinear) << photo.transfer.name;
    EXPECT_NEAR(LinearRgb(photo).pixels[100], codes[100] / full, 1e-6);
  }
  Transfer t;
  std::string error;
  EXPECT_FALSE(TransferOfColorSpace("AdobeRGB", false, &t, &error));
  EXPECT_NE(error.find("AdobeRGB"), std::string::npos);
  ASSERT_TRUE(TransferOfColorSpace("Gamma2.2", false, &t, &error));
  EXPECT_EQ(t.kind, Transfer::kGamma);
  EXPECT_DOUBLE_EQ(t.gamma, 2.2);
}

// photo = black + signal (16-bit linear TIFFs): the prepared EXR is the signal; the black frame
// of another size is refused before anything is written.
TEST(BlackFrameTest, SubtractionRoundTripsAndSizesMustAgree) {
  TempDir dir("black");
  const int w = 20, h = 10;
  std::mt19937 rng(2);
  std::uniform_int_distribution<int> black_code(800, 1600), signal_code(0, 50000);
  std::vector<int> black(w * h * 3), photo(w * h * 3), signal(w * h * 3);
  for (int i = 0; i < w * h * 3; ++i) {
    black[i] = black_code(rng);
    signal[i] = signal_code(rng);
    photo[i] = black[i] + signal[i];
  }
  WriteCodes(dir / "black.tif", w, h, 16, black, "");
  WriteCodes(dir / "photo.tif", w, h, 16, photo, "");
  PhotoPreparationOptions options;
  options.color_space = "linear";  // a raw converter's 16-bit TIFFs
  options.black_frame = dir / "black.tif";
  options.saturation = 1.0;
  PhotoPreparationReport report;
  std::string error;
  ASSERT_TRUE(PreparePhotos({dir / "photo.tif"}, options, &report, &error)) << error;
  ASSERT_EQ(report.photos[0].linear_exr, dir / "photo_linear.exr");
  Image out;
  ASSERT_TRUE(ReadImage(dir / "photo_linear.exr", &out, &error)) << error;
  double worst = 0;
  for (int i = 0; i < w * h * 3; ++i) {
    worst = std::max(worst, std::abs(out.pixels[i] - signal[i] / 65535.0));
  }
  EXPECT_LT(worst, 1e-6);

  std::vector<int> small(10 * 10 * 3, 1000);
  WriteCodes(dir / "small_black.tif", 10, 10, 16, small, "");
  options.black_frame = dir / "small_black.tif";
  options.out_dir = dir / "out";
  EXPECT_FALSE(PreparePhotos({dir / "photo.tif"}, options, &report, &error));
  EXPECT_NE(error.find("small_black.tif"), std::string::npos) << error;
  EXPECT_NE(error.find("10x10"), std::string::npos) << error;
  EXPECT_NE(error.find("20x10"), std::string::npos) << error;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

// Any channel at or above --saturation of full scale is invalid, and nothing else.
TEST(SaturationTest, MarksExactlyTheClippedPixels) {
  TempDir dir("saturation");
  const int w = 16, h = 8;
  std::mt19937 rng(9);
  std::uniform_int_distribution<int> code(0, 255), channel(0, 2), coin(0, 3);
  std::vector<int> codes(w * h * 3);
  std::vector<bool> clipped(w * h, false);
  const int level = 250;  // saturation 250 / 255: codes 250..255 are clipped
  for (int p = 0; p < w * h; ++p) {
    for (int c = 0; c < 3; ++c) codes[p * 3 + c] = std::min(code(rng), level - 1);
    if (coin(rng) == 0) {  // a quarter: one channel at or above the level
      codes[p * 3 + channel(rng)] = level + code(rng) % 6;
      clipped[p] = true;
    } else if (coin(rng) == 0) {
      codes[p * 3 + channel(rng)] = level - 1;  // just below: valid
    }
  }
  WriteCodes(dir / "photo.png", w, h, 8, codes, "sRGB");
  PhotoCodes photo;
  std::string error;
  ASSERT_TRUE(ReadPhotoCodes(dir / "photo.png", &photo, &error)) << error;
  const Image mask = UnsaturatedMask(photo, level / 255.0);
  int mismatches = 0, count = 0;
  for (int p = 0; p < w * h; ++p) {
    mismatches += (mask.pixels[p] == 0.f) != clipped[p];
    count += clipped[p];
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(count, 10);
  // Through PreparePhotos: the valid PNG beside the photo says the same.
  PhotoPreparationOptions options;
  options.saturation = level / 255.0;
  PhotoPreparationReport report;
  ASSERT_TRUE(PreparePhotos({dir / "photo.png"}, options, &report, &error)) << error;
  EXPECT_EQ(report.photos[0].saturated_pixels, count);
  Image written;
  ASSERT_TRUE(ReadImageRaw(dir / "photo_valid.png", &written, &error)) << error;
  for (int p = 0; p < w * h; ++p) EXPECT_EQ(written.pixels[p] == 0.f, clipped[p]) << p;
}

TEST(PreparePhotosTest, NeverOverwritesAnInput) {
  TempDir dir("overwrite");
  WriteCodes(dir / "a.png", 2, 2, 8, std::vector<int>(12, 10), "sRGB");
  WriteCodes(dir / "a_linear.png", 2, 2, 8, std::vector<int>(12, 10), "sRGB");  // stem a_linear
  // a_linear.png's outputs are a_linear_linear.exr ...: no clash; but a photo named like an
  // output is refused.
  std::ofstream(dir / "b_linear.exr").close();
  PhotoPreparationOptions options;
  PhotoPreparationReport report;
  std::string error;
  EXPECT_TRUE(PreparePhotos({dir / "a.png", dir / "a_linear.png"}, options, &report, &error))
      << error;
  WriteCodes(dir / "b.png", 2, 2, 8, std::vector<int>(12, 10), "sRGB");
  EXPECT_FALSE(PreparePhotos({dir / "b.png", dir / "b_linear.exr"}, options, &report, &error));
  EXPECT_NE(error.find("would be overwritten"), std::string::npos) << error;
}

// A minimal DNG (DNG 1.4, one uncompressed 16-bit RGGB mosaic in IFD 0, as the DNG
// specification lays it out), written byte by byte: Debian has no DNG writer. The camera is
// made linear sRGB: ColorMatrix1 (XYZ -> camera) is XYZ -> linear sRGB (D65), AsShotNeutral
// (1, 1, 1), so LibRaw's camera-to-sRGB matrix is the identity. `rgb(x, y)` is the linear
// value, in [0, 1] of white - black, that the mosaic samples at each site.
void WriteDng(const std::string& path, int w, int h, int black, int white,
              const std::function<Eigen::Vector3d(int, int)>& rgb) {
  std::vector<uint8_t> mosaic;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int channel = (y % 2) + (x % 2);  // R G / G B
      const int code = black + static_cast<int>(std::lround(rgb(x, y)[channel] * (white - black)));
      mosaic.push_back(code & 0xff);
      mosaic.push_back(code >> 8);
    }
  }
  struct Entry {
    uint16_t tag, type;
    uint32_t count;
    std::vector<uint8_t> bytes;
  };
  std::vector<Entry> entries;
  auto le = [](std::vector<uint8_t>* b, uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b->push_back((v >> (8 * i)) & 0xff);
  };
  auto add = [&](uint16_t tag, uint16_t type, std::vector<int64_t> values) {
    const int size = type == 1 ? 1 : type == 3 ? 2 : 4;  // BYTE, SHORT, LONG / (S)RATIONAL parts
    Entry e{tag, type, static_cast<uint32_t>(type >= 5 ? values.size() / 2 : values.size()), {}};
    for (int64_t v : values) le(&e.bytes, static_cast<uint64_t>(v), size);
    entries.push_back(e);
  };
  auto ascii = [&](uint16_t tag, const std::string& text) {
    Entry e{tag, 2, static_cast<uint32_t>(text.size() + 1), {text.begin(), text.end()}};
    e.bytes.push_back(0);
    entries.push_back(e);
  };
  const double xyz_to_srgb[9] = {3.2404542, -1.5371385, -0.4985314, -0.9692660, 1.8760108,
                                 0.0415560, 0.0556434,  -0.2040259, 1.0572252};
  std::vector<int64_t> color_matrix;
  for (double v : xyz_to_srgb)
    color_matrix.insert(color_matrix.end(), {std::lround(v * 1e6), 1000000});
  add(254, 4, {0});                                    // NewSubfileType: the main image
  add(256, 4, {w});                                    // ImageWidth
  add(257, 4, {h});                                    // ImageLength
  add(258, 3, {16});                                   // BitsPerSample
  add(259, 3, {1});                                    // Compression: none
  add(262, 3, {32803});                                // PhotometricInterpretation: CFA
  ascii(271, "ivory");                                 // Make
  ascii(272, "synthetic");                             // Model
  add(273, 4, {0});                                    // StripOffsets (patched below)
  add(274, 3, {1});                                    // Orientation
  add(277, 3, {1});                                    // SamplesPerPixel
  add(278, 4, {h});                                    // RowsPerStrip
  add(279, 4, {static_cast<int64_t>(mosaic.size())});  // StripByteCounts
  add(284, 3, {1});                                    // PlanarConfiguration
  add(33421, 3, {2, 2});                               // CFARepeatPatternDim
  add(33422, 1, {0, 1, 1, 2});                         // CFAPattern: RGGB
  add(50706, 1, {1, 4, 0, 0});                         // DNGVersion
  add(50707, 1, {1, 1, 0, 0});                         // DNGBackwardVersion
  ascii(50708, "ivory synthetic");                     // UniqueCameraModel
  add(50714, 4, {black});                              // BlackLevel
  add(50717, 4, {white});                              // WhiteLevel
  add(50721, 10, color_matrix);                        // ColorMatrix1
  add(50728, 5, {1, 1, 1, 1, 1, 1});                   // AsShotNeutral
  add(50778, 3, {21});                                 // CalibrationIlluminant1: D65
  std::vector<uint8_t> file = {'I', 'I', 42, 0};
  le(&file, 8, 4);
  const size_t ifd_size = 2 + 12 * entries.size() + 4;
  std::vector<uint8_t> extra;  // values longer than 4 bytes, after the IFD
  std::vector<std::vector<uint8_t>> fields;
  for (const Entry& e : entries) {
    std::vector<uint8_t> field = e.bytes;
    if (field.size() > 4) {
      const size_t offset = 8 + ifd_size + extra.size();
      extra.insert(extra.end(), e.bytes.begin(), e.bytes.end());
      if (extra.size() % 2) extra.push_back(0);
      field.clear();
      le(&field, offset, 4);
    }
    field.resize(4, 0);
    fields.push_back(field);
  }
  const size_t data_offset = 8 + ifd_size + extra.size();
  le(&file, entries.size(), 2);
  for (size_t i = 0; i < entries.size(); ++i) {
    le(&file, entries[i].tag, 2);
    le(&file, entries[i].type, 2);
    le(&file, entries[i].count, 4);
    if (entries[i].tag == 273) {
      fields[i].clear();
      le(&fields[i], data_offset, 4);
    }
    file.insert(file.end(), fields[i].begin(), fields[i].end());
  }
  le(&file, 0, 4);  // no next IFD
  file.insert(file.end(), extra.begin(), extra.end());
  file.insert(file.end(), mosaic.begin(), mosaic.end());
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(file.data()), static_cast<std::streamsize>(file.size()));
}

// A raw photo through LibRaw (OIIO's raw plugin): the mosaic's black level subtracted, scaled by
// white - black, demosaiced, decoded linear, so the photo path gives the linear values the
// mosaic sampled. Two flat halves; pixels 3 or more away from their edge (the demosaic
// interpolates across it).
TEST(RawPhotoTest, ADngIsReadAsTheLinearValuesItsMosaicSampled) {
  TempDir dir("raw");
  const int w = 32, h = 24, black = 256, white = 65535;
  const Eigen::Vector3d left(0.2, 0.4, 0.6), right(0.5, 0.3, 0.1);
  auto rgb = [&](int x, int) { return x < w / 2 ? left : right; };
  WriteDng(dir / "photo.dng", w, h, black, white, rgb);
  PhotoCodes photo;
  std::string error;
  ASSERT_TRUE(ReadPhotoCodes(dir / "photo.dng", &photo, &error)) << error;
  EXPECT_EQ(photo.format, "raw");
  EXPECT_EQ(photo.transfer.kind, Transfer::kLinear);
  const Image linear = LinearRgb(photo);
  ASSERT_EQ(linear.width, w);
  ASSERT_EQ(linear.height, h);
  double worst = 0;
  for (int y = 3; y < h - 3; ++y) {
    for (int x = 3; x < w - 3; ++x) {
      if (std::abs(x + 0.5 - w / 2) < 3) continue;
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(linear.at(x, y, c) - rgb(x, y)[c]));
    }
  }
  EXPECT_LT(worst, 1e-3);  // measured 3e-5 (LibRaw's matrix from the 6-digit ColorMatrix1)
  // Too small for LibRaw (it refuses images under 22 pixels a side), the same DNG is a plain TIFF
  // to OIIO: a one-channel mosaic, which must not pass for a grey sRGB photo.
  WriteDng(dir / "small.dng", 16, 16, black, white, rgb);
  EXPECT_FALSE(ReadPhotoCodes(dir / "small.dng", &photo, &error));
  EXPECT_NE(error.find("small.dng"), std::string::npos) << error;
  EXPECT_NE(error.find("mosaic"), std::string::npos) << error;
}

}  // namespace
}  // namespace ivory
