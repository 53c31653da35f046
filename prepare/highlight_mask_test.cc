// Highlight masks: the SUV rotation, the specular share on pixels of known diffuse and specular
// parts, and the highlights of ivory's beauty renders.
#include "prepare/highlight_mask.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "data/capture_rig.h"
#include "data/synthetic_capture.h"
#include "render/renderer.h"
#include "tests/test_scenes.h"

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
  options.window_radius = 5;     // a one-row photo has no tooth size to take the window from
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

// A grey photo (no chroma: the SUV share cannot work) of a smooth dome of shading on a disc
// mask, and a compact highlight: the spatial share finds the highlight and nothing else, the
// dark rim included, and the pixels outside the mask never enter the tooth's estimate (a bright
// or black background gives the same mask).
TEST(HighlightTest, SpatialShareFindsACompactHighlightOnAGreyDome) {
  const int size = 48;
  const double radius = 20, cx = 24, cy = 24, hx = 30, hy = 18;
  Image mask(size, size, 1);
  auto photo = [&](float background) {
    Image p(size, size, 3);
    for (int y = 0; y < size; ++y) {
      for (int x = 0; x < size; ++x) {
        const double r2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
        const bool in = r2 < radius * radius;
        mask.at(x, y, 0) = in ? 1.f : 0.f;
        const double shade = 0.2 + 0.6 * (1 - r2 / (radius * radius));
        const double spec = std::exp(-((x - hx) * (x - hx) + (y - hy) * (y - hy)) / 2.0);
        for (int c = 0; c < 3; ++c) p.at(x, y, c) = in ? float(shade + spec) : background;
      }
    }
    return p;
  };
  HighlightResult dark, bright;
  std::string error;
  ASSERT_TRUE(DetectHighlights(photo(0.f), &mask, HighlightOptions(), &dark, &error)) << error;
  ASSERT_TRUE(DetectHighlights(photo(5.f), &mask, HighlightOptions(), &bright, &error)) << error;
  EXPECT_FALSE(dark.used_suv);  // grey: no chroma to trust
  EXPECT_TRUE(dark.used_spatial);
  // The window from the mask: 1.25 times the median chessboard distance of the disc's pixels to
  // the nearest pixel outside it, found here by brute force.
  std::vector<int> distances;
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      if (mask.at(x, y, 0) == 0.f) continue;
      int nearest = std::min({x + 1, y + 1, size - x, size - y});
      for (int yy = 0; yy < size; ++yy) {
        for (int xx = 0; xx < size; ++xx) {
          if (mask.at(xx, yy, 0) == 0.f) {
            nearest = std::min(nearest, std::max(std::abs(xx - x), std::abs(yy - y)));
          }
        }
      }
      distances.push_back(nearest);
    }
  }
  std::nth_element(distances.begin(), distances.begin() + (distances.size() - 1) / 2,
                   distances.end());
  EXPECT_EQ(dark.window_radius,
            static_cast<int>(std::lround(1.25 * distances[(distances.size() - 1) / 2])));
  EXPECT_GE(dark.window_radius, 5);  // wider than the highlight (sigma 1 pixel)
  EXPECT_EQ(dark.highlights.pixels, bright.highlights.pixels);
  int far_flagged = 0;
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const double d2 = (x - hx) * (x - hx) + (y - hy) * (y - hy);
      if (d2 <= 1) {
        EXPECT_EQ(dark.highlights.at(x, y, 0), 1.f) << x << "," << y;
      }
      far_flagged += d2 > 9 && dark.highlights.at(x, y, 0) != 0.f;
    }
  }
  EXPECT_EQ(far_flagged, 0);
  EXPECT_GT(dark.highlight_pixels, 4);
}

// On ivory's own renders: the beauty pass (GGX highlights of the point light) against the image
// pass of the same view (delta reflection: no highlight of a point light). A tooth pixel is a
// true highlight where the beauty pass adds more than half of the image pass's value (a
// specular share above 1/3) and more than 20 % of the tooth's median value; the mask, at its
// default threshold, must find 90 % of them and flag at most 5 % of the tooth's pixels that
// are not. The image pass itself, a photo without highlights, must get at most 5 % flagged.
struct HighlightScore {
  int tooth_pixels = 0, truth_pixels = 0;
  double recall = 0, false_positives = 0;  // of the truth; of the tooth's pixels
  double flagged_without_highlights = 0;   // of the tooth's pixels, on the image pass
};

struct Renders {
  Image image, beauty;
};

Renders RenderBothPasses(const Renderer& renderer, int light, RenderOptions options) {
  Renders r;
  r.image = renderer.Render(0, light, options);
  options.beauty = true;
  r.beauty = renderer.Render(0, light, options);
  return r;
}

// `ho` with the light's colour of `light`.
HighlightScore Score(const Scene& scene, const Image& tooth, int light, const Renders& renders,
                     HighlightOptions ho, const char* name) {
  HighlightScore score;
  const Image& image = renders.image;
  const Image& beauty = renders.beauty;
  std::string error;
  ho.light_color = scene.lights[light].intensity.matrix();
  HighlightResult result, on_image;
  EXPECT_TRUE(DetectHighlights(beauty, &tooth, ho, &result, &error)) << error;
  EXPECT_TRUE(DetectHighlights(image, &tooth, ho, &on_image, &error)) << error;
  const int pixels = tooth.width * tooth.height;
  std::vector<double> tooth_values;
  for (int p = 0; p < pixels; ++p) {
    if (tooth.pixels[p] != 0.f) {
      tooth_values.push_back(image.pixels[p * 3] + image.pixels[p * 3 + 1] +
                             image.pixels[p * 3 + 2]);
    }
  }
  score.tooth_pixels = static_cast<int>(tooth_values.size());
  if (tooth_values.empty()) return score;
  std::nth_element(tooth_values.begin(), tooth_values.begin() + tooth_values.size() / 2,
                   tooth_values.end());
  const double median = tooth_values[tooth_values.size() / 2];
  int found = 0, false_positives = 0;
  for (int p = 0; p < pixels; ++p) {
    if (tooth.pixels[p] == 0.f) continue;
    double added = 0, diffuse = 0;
    for (int c = 0; c < 3; ++c) {
      added += beauty.pixels[p * 3 + c] - image.pixels[p * 3 + c];
      diffuse += image.pixels[p * 3 + c];
    }
    // Dark silhouette pixels, where two renders' noise alone exceeds half the value, excluded.
    const bool is_highlight = added > 0.5 * diffuse && added > 0.2 * median;
    const bool detected = result.highlights.pixels[p] != 0.f;
    score.truth_pixels += is_highlight;
    found += is_highlight && detected;
    false_positives += detected && !is_highlight;
  }
  score.recall = double(found) / std::max(1, score.truth_pixels);
  score.false_positives = double(false_positives) / score.tooth_pixels;
  score.flagged_without_highlights = double(on_image.highlight_pixels) / score.tooth_pixels;
  std::printf(
      "%s, light %d: %d tooth pixels, %d highlight pixels, recall %.3f, false positives %.3f of "
      "the tooth (k %.3f, SUV %d, spatial %d, window %d); on the image pass %.3f flagged\n",
      name, light, score.tooth_pixels, score.truth_pixels, score.recall, score.false_positives,
      result.diffuse_ratio, result.used_suv, result.used_spatial, result.window_radius,
      score.flagged_without_highlights);
  return score;
}

void ExpectFound(const HighlightScore& score, int light) {
  EXPECT_GT(score.truth_pixels, 10) << light;  // a view with highlights to find
  EXPECT_GE(score.recall, 0.9) << light;
  EXPECT_LE(score.false_positives, 0.05) << light;
  EXPECT_LE(score.flagged_without_highlights, 0.05) << light;
}

// The two-region sphere tooth of the renderer's tests (enamel r 4 mm, dentin r 2 mm) at 40 x 40,
// under a white and a warm light; its pixels are the centres whose ray meets the enamel sphere.
Scene SphereToothScene(const Medium& enamel, const Medium& dentin, Image* tooth) {
  Scene scene;
  const int size = 40;
  scene.cameras.push_back(testing::LookAtCamera("c", {0, 0, 60}, size, size, 250));
  testing::AddPointLights({{20, -30, 80}, {-40, 10, 70}}, 1e4, &scene);
  scene.lights[1].intensity = Rgb(1.0e4, 0.95e4, 0.85e4);  // a warmer light
  scene.teeth.push_back(testing::MakeSphereTooth(4, 2, enamel, dentin, /*subdivisions=*/4));
  const Camera& camera = scene.cameras[0];
  *tooth = Image(size, size, 1);
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const Eigen::Vector3d d = testing::ReferenceCameraRay(camera, x + 0.5, y + 0.5);
      const Eigen::Vector3d c = testing::ReferenceCameraCenter(camera);
      const double b = c.dot(d), disc = b * b - (c.squaredNorm() - 16.0);
      tooth->at(x, y, 0) = disc > 0 ? 1.f : 0.f;
    }
  }
  return scene;
}

// Both passes of the sphere tooth under each of its two lights (light l at seed first_seed + l),
// at 128 spp: the truth is the difference of two Monte Carlo renders, and below ~100 spp its
// noise alone passes the thresholds on pixels beside the highlights (yellow media: recall
// 0.61-0.69 at 32 spp, 0.89-0.94 at 64, 1.0 at 128).
std::vector<Renders> RenderSphereTooth(const Scene& scene, int max_depth, uint64_t first_seed) {
  std::string error;
  auto renderer = Renderer::Create(scene, &error);
  EXPECT_TRUE(renderer) << error;
  std::vector<Renders> out;
  for (int light = 0; renderer && light < 2; ++light) {
    RenderOptions options;
    options.spp = 128;
    options.max_depth = max_depth;
    options.seed = first_seed + light;
    out.push_back(RenderBothPasses(*renderer, light, options));
  }
  return out;
}

TEST(HighlightTest, FindsTheBeautyPassHighlightsOfARenderedTooth) {
  // Yellow, absorbing media of achromatic extinction: the colour comes from the albedos, so the
  // Monte Carlo noise of the colour (spectral MIS weights) stays small, and |UV| is ~1/3 of S.
  Image tooth;
  const Scene scene =
      SphereToothScene(testing::MakeMedium(Rgb::Constant(4.0), Rgb(0.85, 0.7, 0.5)),
                       testing::MakeMedium(Rgb::Constant(8.0), Rgb(0.8, 0.6, 0.4)), &tooth);
  // max_depth 4: the media absorb, deeper paths add little.
  const std::vector<Renders> renders = RenderSphereTooth(scene, /*max_depth=*/4, 3);
  ASSERT_EQ(renders.size(), 2u);
  for (int light = 0; light < 2; ++light) {
    const HighlightScore score = Score(scene, tooth, light, renders[light], HighlightOptions(),
                                       "yellow, auto (SUV and spatial)");
    ASSERT_GT(score.tooth_pixels, 300);
    ExpectFound(score, light);
  }
}

// Near-white, translucent media (the smoke scene's, literature-like: albedos 0.97-0.99 and
// sigma_t 1-1.5 /mm in the enamel): |UV| is 3-10 % of S, below the renders' chroma noise.
TEST(HighlightTest, FindsTheHighlightsOfANearWhiteSphereTooth) {
  Image tooth;
  const Scene scene =
      SphereToothScene(testing::MakeMedium(Rgb(1.0, 1.2, 1.5), Rgb(0.99, 0.98, 0.97)),
                       testing::MakeMedium(Rgb(3, 3.5, 4), Rgb(0.95, 0.9, 0.8)), &tooth);
  // max_depth 8: albedos near 1, longer paths than the yellow media's.
  const std::vector<Renders> all = RenderSphereTooth(scene, /*max_depth=*/8, 5);
  ASSERT_EQ(all.size(), 2u);
  for (int light = 0; light < 2; ++light) {
    const Renders& renders = all[light];
    const HighlightScore score =
        Score(scene, tooth, light, renders, HighlightOptions(), "near-white, auto (spatial)");
    ExpectFound(score, light);
    // The SUV share alone, for the record (its k |UV| is chroma noise here: see the README).
    HighlightOptions suv;
    suv.method = HighlightMethod::kSuv;
    Score(scene, tooth, light, renders, suv, "near-white, SUV alone");
  }
}

// ivory_synth's literature incisor (one tooth, the centre camera, no backdrop) as a real capture
// images a tooth: the rig's frame at 4 x 64 x 48 pixels (the rig fits the focal length to the
// frame; at 64 x 48 the tooth is 14 pixels wide) cropped to the crown, the rows below the
// cervical centre (the root is in the gums of a real mouth), plus a 2-pixel margin: the crown
// is ~60 pixels wide, 12 windows of the sphere tests' radius 5. A white and a warm point light
// 1 m away on either side of the camera.
constexpr double kIncisorZoom = 4;
Scene IncisorCrownScene(Image* tooth) {
  SyntheticCaptureOptions o;
  o.teeth = 1;
  o.cameras = 1;
  o.lights = 2;
  o.backdrop = false;
  o.width = static_cast<int>(std::lround(64 * kIncisorZoom));
  o.height = static_cast<int>(std::lround(48 * kIncisorZoom));
  Scene scene, truth;
  std::string error;
  EXPECT_TRUE(BuildSyntheticCapture(o, &scene, &truth, &error)) << error;
  if (scene.cameras.empty()) return scene;
  const Image full = RasteriseMask(scene, 0);
  Camera& camera = scene.cameras[0];
  const Eigen::Vector2d cervical =
      ProjectToPixel(camera, ToCamera(camera, Eigen::Vector3d::Zero()));
  int x0 = full.width, y0 = full.height, x1 = -1, y1 = -1;
  for (int y = 0; y < full.height; ++y) {
    for (int x = 0; x < full.width; ++x) {
      if (full.at(x, y, 0) == 0.f) continue;
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  }
  y0 = std::max(y0, static_cast<int>(std::floor(cervical.y())) + 2);
  const int margin = 2;
  x0 = std::max(0, x0 - margin), y0 = std::max(0, y0 - margin);
  x1 = std::min(full.width - 1, x1 + margin), y1 = std::min(full.height - 1, y1 + margin);
  camera.cx -= x0;
  camera.cy -= y0;
  camera.width = x1 - x0 + 1;
  camera.height = y1 - y0 + 1;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const Eigen::Vector3d& p : scene.teeth[0].enamel_mesh.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d target = 0.5 * (lo + hi);  // the rig's
  scene.lights[0].position = target + 1000 * Eigen::Vector3d(0.3, 0.3, 1).normalized();
  scene.lights[1].position = target + 1000 * Eigen::Vector3d(-0.4, 0.1, 1).normalized();
  scene.lights[1].intensity = scene.lights[0].intensity * Rgb(1.0, 0.95, 0.85);  // warmer
  *tooth = RasteriseMask(scene, 0);
  return scene;
}

// The crown's renders are stored (prepare/testdata): the literature media (g ~0.96, albedo
// ~0.997) make the point light's connections spiky, and the truth, a difference of two renders,
// is noise-dominated far above what a test can render in seconds: the crown's truth has 482
// pixels at 256 spp and 119 at 2048 (white light), most of the 256-spp ones noise.
constexpr int kIncisorSpp = 2048;
std::string IncisorRenderPath(int light, const std::string& pass) {
  return std::string(IVORY_HIGHLIGHT_TESTDATA) + "/incisor_crown_light" + std::to_string(light) +
         "_" + pass + ".exr";
}

TEST(HighlightTest, FindsTheHighlightsOfTheLiteratureIncisorSeenClose) {
  Image tooth;
  const Scene scene = IncisorCrownScene(&tooth);
  int x0 = tooth.width, x1 = -1;
  for (int y = 0; y < tooth.height; ++y) {
    for (int x = 0; x < tooth.width; ++x) {
      if (tooth.at(x, y, 0) != 0.f) x0 = std::min(x0, x), x1 = std::max(x1, x);
    }
  }
  EXPECT_GE(x1 - x0 + 1, 55);  // the crown many windows wide
  for (int light = 0; light < 2; ++light) {
    Renders renders;
    std::string error;
    ASSERT_TRUE(ReadImageRaw(IncisorRenderPath(light, "image"), &renders.image, &error)) << error;
    ASSERT_TRUE(ReadImageRaw(IncisorRenderPath(light, "beauty"), &renders.beauty, &error)) << error;
    for (const Image* render : {&renders.image, &renders.beauty}) {
      ASSERT_EQ(render->width, tooth.width) << "stale test data: rerun DISABLED_RenderIncisorCrown";
      ASSERT_EQ(render->height, tooth.height);
      ASSERT_EQ(render->channels, 3);
    }
    const HighlightScore score =
        Score(scene, tooth, light, renders, HighlightOptions(), "incisor crown, auto");
    ExpectFound(score, light);
    // For the record: the radius tuned on the 33-pixel sphere tooth is too narrow for a crown
    // 60 pixels wide (its highlights survive the opening), and SUV alone (chroma noise).
    HighlightOptions fixed;
    fixed.window_radius = 5;
    Score(scene, tooth, light, renders, fixed, "incisor crown, window 5");
    HighlightOptions suv;
    suv.method = HighlightMethod::kSuv;
    Score(scene, tooth, light, renders, suv, "incisor crown, SUV alone");
  }
}

// Writes the renders above into the current directory (6 minutes here, niced): from
// prepare/testdata, ../../build/prepare/highlight_mask_test --gtest_also_run_disabled_tests
// --gtest_filter='*RenderIncisorCrown*'
TEST(HighlightTest, DISABLED_RenderIncisorCrown) {
  Image tooth;
  const Scene scene = IncisorCrownScene(&tooth);
  std::string error;
  auto renderer = Renderer::Create(scene, &error);
  ASSERT_TRUE(renderer) << error;
  for (int light = 0; light < 2; ++light) {
    RenderOptions options;
    options.spp = kIncisorSpp;
    options.max_depth = 8;  // as the near-white sphere's
    options.seed = 7 + light;
    const Renders renders = RenderBothPasses(*renderer, light, options);
    const std::string stem = "incisor_crown_light" + std::to_string(light);
    ASSERT_TRUE(WriteExr(stem + "_image.exr", renders.image, &error)) << error;
    ASSERT_TRUE(WriteExr(stem + "_beauty.exr", renders.beauty, &error)) << error;
  }
}

}  // namespace
}  // namespace ivory
