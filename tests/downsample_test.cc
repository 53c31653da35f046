// In tests/ (integration): it checks the downsampled intrinsics with the renderer's camera model,
// which data/ must not depend on.
#include "data/downsample.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "data/scene.h"
#include "render/pinhole_camera.h"

namespace ivory {
namespace {

Camera MakeCamera(const std::string& name, int w, int h) {
  Camera c;
  c.name = name;
  c.width = w;
  c.height = h;
  c.fx = 900.0;
  c.fy = 850.0;
  c.cx = 0.43 * w;
  c.cy = 0.57 * h;
  Eigen::Matrix3d r = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  c.world_to_camera.leftCols<3>() = r;
  c.world_to_camera.col(3) = Eigen::Vector3d(1.5, -2.0, 300.0);
  return c;
}

// A photo whose pixel (x, y, c) = 100 y + 10 x + c: block means are known in closed form.
Image RampPhoto(int w, int h) {
  Image img(w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) img.at(x, y, c) = 100.f * y + 10.f * x + c;
    }
  }
  return img;
}

Scene MakeScene(int w, int h) {
  Scene s;
  s.cameras.push_back(MakeCamera("center", w, h));
  s.cameras.push_back(MakeCamera("left", w + 3, h + 1));
  PointLight l;
  l.name = "L00";
  s.lights.push_back(l);
  Photo p;
  p.camera = "center";
  p.light = "L00";
  p.file = "photos/center_L00.exr";
  p.camera_index = 0;
  p.light_index = 0;
  p.image = RampPhoto(w, h);
  s.images.push_back(p);
  return s;
}

TEST(DownsampleTest, IntrinsicsScaleProjections) {
  const Scene in = MakeScene(97, 64);
  for (int k : {2, 3, 5}) {
    Scene out;
    std::string error;
    ASSERT_TRUE(DownsampleScene(in, k, &out, &error)) << error;
    for (size_t ci = 0; ci < in.cameras.size(); ++ci) {
      const Camera& a = in.cameras[ci];
      const Camera& b = out.cameras[ci];
      EXPECT_EQ(b.width, a.width / k);
      EXPECT_EQ(b.height, a.height / k);
      EXPECT_EQ(b.world_to_camera, a.world_to_camera);
      const PinholeCamera full(a), low(b);
      for (const Eigen::Vector3d& world :
           {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(4.5, -3.0, 2.0),
            Eigen::Vector3d(-7.0, 6.0, -10.0)}) {
        Eigen::Vector2d pa, pb;
        ASSERT_TRUE(full.Project(world, &pa));
        ASSERT_TRUE(low.Project(world, &pb));
        EXPECT_NEAR(pb.x(), pa.x() / k, 1e-9);
        EXPECT_NEAR(pb.y(), pa.y() / k, 1e-9);
      }
      // The ray through a low-resolution pixel's centre is the ray through the centre of the
      // KxK block it covers.
      const Eigen::Vector3d da = full.Direction(k * (3 + 0.5), k * (2 + 0.5));
      const Eigen::Vector3d db = low.Direction(3 + 0.5, 2 + 0.5);
      EXPECT_NEAR((da - db).norm(), 0.0, 1e-12);
    }
  }
}

TEST(DownsampleTest, BoxFilterIsTheBlockMean) {
  const int k = 3;
  const Scene in = MakeScene(8, 7);  // 8 = 2*3 + 2, 7 = 2*3 + 1: remainders dropped
  Scene out;
  std::string error;
  ASSERT_TRUE(DownsampleScene(in, k, &out, &error)) << error;
  const Image& img = out.images[0].image;
  ASSERT_EQ(img.width, 2);
  ASSERT_EQ(img.height, 2);
  ASSERT_EQ(img.channels, 3);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 2; ++x) {
      for (int c = 0; c < 3; ++c) {
        // Mean of 100 sy + 10 sx + c over sy in {3y..3y+2}, sx in {3x..3x+2}.
        const double expected = 100.0 * (3 * y + 1) + 10.0 * (3 * x + 1) + c;
        EXPECT_FLOAT_EQ(img.at(x, y, c), expected) << x << "," << y << "," << c;
      }
    }
  }
  // A single bright pixel spreads as 1/K² over its block only.
  Image spot(6, 6, 3);
  spot.at(4, 1, 1) = 9.f;
  const Image low = BoxDownsample(spot, 3);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 2; ++x) {
      EXPECT_FLOAT_EQ(low.at(x, y, 1), (x == 1 && y == 0) ? 1.f : 0.f);
      EXPECT_FLOAT_EQ(low.at(x, y, 0), 0.f);
    }
  }
}

TEST(DownsampleTest, BoxFilterMatchesTheExactMeanForEveryFactorAndChannel) {
  // Photos of 1 to 5 channels, every factor a fit uses, remainders on both axes: each output is
  // the mean of its K x K block (in double) to float accumulation rounding, relative to the
  // block's largest value (OpenImageIO sums in float).
  double worst = 0;
  for (int channels : {1, 3, 4, 5}) {
    for (int k = 2; k <= 8; ++k) {
      Image img(5 * k + k - 1, 3 * k + 1, channels);
      for (size_t i = 0; i < img.pixels.size(); ++i) {
        img.pixels[i] = 1000.f * std::abs(std::sin(0.37f * i + channels)) + 1e-3f * i;
      }
      const Image low = BoxDownsample(img, k);
      ASSERT_EQ(low.width, 5);
      ASSERT_EQ(low.height, 3);
      ASSERT_EQ(low.channels, channels);
      for (int y = 0; y < low.height; ++y) {
        for (int x = 0; x < low.width; ++x) {
          for (int c = 0; c < channels; ++c) {
            double sum = 0, largest = 0;
            for (int sy = y * k; sy < (y + 1) * k; ++sy) {
              for (int sx = x * k; sx < (x + 1) * k; ++sx) {
                sum += img.at(sx, sy, c);
                largest = std::max(largest, std::abs(double(img.at(sx, sy, c))));
              }
            }
            const double error = std::abs(low.at(x, y, c) - sum / (k * k)) / largest;
            worst = std::max(worst, error);
            ASSERT_LE(error, 1e-6) << "K " << k << " channel " << c << " at " << x << "," << y;
          }
        }
      }
    }
  }
  char worst_text[32];
  std::snprintf(worst_text, sizeof(worst_text), "%.3g", worst);
  RecordProperty("worst_relative_error", worst_text);
}

TEST(DownsampleTest, MaskIsConservative) {
  Scene in = MakeScene(6, 4);
  Image mask(6, 4, 1);
  for (float& v : mask.pixels) v = 1.f;
  mask.at(3, 0, 0) = 0.f;  // one invalid pixel in block (1, 0)
  mask.at(5, 3, 0) = 0.f;  // one in block (2, 1)
  in.images[0].mask = mask;
  Scene out;
  std::string error;
  ASSERT_TRUE(DownsampleScene(in, 2, &out, &error)) << error;
  const Image& m = out.images[0].mask;
  ASSERT_EQ(m.width, 3);
  ASSERT_EQ(m.height, 2);
  ASSERT_EQ(m.channels, 1);
  const float expected[2][3] = {{1, 0, 1}, {1, 1, 0}};
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 3; ++x) EXPECT_EQ(m.at(x, y, 0), expected[y][x]) << x << "," << y;
  }
  // A multi-channel mask is read by its first channel; any nonzero value is valid.
  Image rgb_mask(4, 2, 3);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 4; ++x) {
      rgb_mask.at(x, y, 0) = x < 2 ? 0.25f : (x == 2 ? 0.f : 1.f);
      rgb_mask.at(x, y, 1) = 1.f;  // ignored
    }
  }
  const Image low = ConservativeMaskDownsample(rgb_mask, 2);
  ASSERT_EQ(low.channels, 1);
  EXPECT_EQ(low.at(0, 0, 0), 1.f);
  EXPECT_EQ(low.at(1, 0, 0), 0.f);
}

TEST(DownsampleTest, AbsentMaskAndUnloadedPhotoStayEmpty) {
  Scene in = MakeScene(10, 10);
  in.images[0].image = Image();
  Scene out;
  std::string error;
  ASSERT_TRUE(DownsampleScene(in, 5, &out, &error)) << error;
  EXPECT_TRUE(out.images[0].image.pixels.empty());
  EXPECT_TRUE(out.images[0].mask.pixels.empty());
  EXPECT_EQ(out.images[0].file, in.images[0].file);
  EXPECT_EQ(out.cameras[0].width, 2);
}

TEST(DownsampleTest, FactorOneIsAnIdenticalCopy) {
  Scene in = MakeScene(9, 5);
  in.images[0].mask = Image(9, 5, 1);
  in.images[0].mask.at(2, 3, 0) = 1.f;
  in.render.spp = 17;
  Scene out;
  std::string error;
  ASSERT_TRUE(DownsampleScene(in, 1, &out, &error)) << error;
  ASSERT_EQ(out.cameras.size(), in.cameras.size());
  for (size_t i = 0; i < in.cameras.size(); ++i) {
    EXPECT_EQ(out.cameras[i].name, in.cameras[i].name);
    EXPECT_EQ(out.cameras[i].width, in.cameras[i].width);
    EXPECT_EQ(out.cameras[i].height, in.cameras[i].height);
    EXPECT_EQ(out.cameras[i].fx, in.cameras[i].fx);
    EXPECT_EQ(out.cameras[i].fy, in.cameras[i].fy);
    EXPECT_EQ(out.cameras[i].cx, in.cameras[i].cx);
    EXPECT_EQ(out.cameras[i].cy, in.cameras[i].cy);
    EXPECT_EQ(out.cameras[i].world_to_camera, in.cameras[i].world_to_camera);
  }
  EXPECT_EQ(out.render.spp, 17);
  EXPECT_EQ(out.images[0].image.pixels, in.images[0].image.pixels);
  EXPECT_EQ(out.images[0].mask.pixels, in.images[0].mask.pixels);
  EXPECT_EQ(out.images[0].mask.channels, 1);
}

TEST(DownsampleTest, Errors) {
  const Scene in = MakeScene(10, 6);  // the second camera is 13x7
  Scene out;
  std::string error;
  EXPECT_FALSE(DownsampleScene(in, 0, &out, &error));
  EXPECT_NE(error.find("0"), std::string::npos) << error;
  EXPECT_FALSE(DownsampleScene(in, -2, &out, &error));
  EXPECT_NE(error.find("-2"), std::string::npos) << error;
  // 6 / 7 = 0 rows for the first camera.
  EXPECT_FALSE(DownsampleScene(in, 7, &out, &error));
  EXPECT_NE(error.find("center"), std::string::npos) << error;
  EXPECT_NE(error.find("1/7"), std::string::npos) << error;
  // A photo that does not match its camera.
  Scene bad = MakeScene(10, 6);
  bad.images[0].image = RampPhoto(10, 5);
  EXPECT_FALSE(DownsampleScene(bad, 2, &out, &error));
  EXPECT_NE(error.find("images[0]"), std::string::npos) << error;
  EXPECT_NE(error.find("10x5"), std::string::npos) << error;
  // Nothing was written on failure.
  EXPECT_TRUE(out.cameras.empty());
}

}  // namespace
}  // namespace ivory
