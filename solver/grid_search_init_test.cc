#include "solver/grid_search_init.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "model/henyey_greenstein.h"
#include "render/volume_path_tracer.h"
#include "tests/test_scenes.h"

namespace ivory {
namespace {

using testing::LookAtCamera;
using testing::MakeSphereTooth;

constexpr double kRadius = 3.0;  // mm, enamel sphere at the origin

// A sphere tooth seen by two 24x24 cameras under four point lights; no photos yet.
Scene MakeSphereScene(const Medium& medium) {
  Scene scene;
  scene.render.max_depth = 64;
  scene.render.spp = 16;
  scene.teeth.push_back(MakeSphereTooth(kRadius, 2.0, medium, medium, 3));
  scene.cameras.push_back(LookAtCamera("front", {0, 0, 20}, 24, 24, 60));
  scene.cameras.push_back(LookAtCamera("side", {15, 3, 13}, 24, 24, 60));
  const Eigen::Vector3d light_positions[4] = {{0, 0, 30}, {22, 10, 18}, {-24, 4, 16}, {2, -26, 12}};
  for (int i = 0; i < 4; ++i) {
    PointLight light;
    light.name = "L" + std::to_string(i);
    light.position = light_positions[i];
    light.intensity = Rgb(900, 800, 1000);
    scene.lights.push_back(light);
  }
  return scene;
}

// Mask of pixels whose centre ray hits the sphere, 2 px inside its silhouette (so the mesh's
// facetting at the rim does not matter).
Image SphereMask(const Camera& camera) {
  Image mask(camera.width, camera.height, 1);
  const Eigen::Vector3d o = testing::ReferenceCameraCenter(camera);
  const double pixel_angle = 1.0 / camera.fx;
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector3d d = testing::ReferenceCameraRay(camera, x + 0.5, y + 0.5);
      // Angle between the ray and the direction to the centre, against the silhouette's.
      const double angle = std::acos(std::min(1.0, d.dot(-o.normalized())));
      const double silhouette = std::asin(kRadius / o.norm());
      mask.at(x, y, 0) = angle < silhouette - 2 * pixel_angle ? 1.f : 0.f;
    }
  }
  return mask;
}

// Renders every camera x light photo of `truth` (with its masks), times `scale`.
void AddPhotos(const Scene& truth, double scale, int spp, Scene* scene) {
  VolumePathTracer tracer(truth);
  RenderOptions options;
  options.spp = spp;
  options.seed = 1;
  scene->images.clear();
  for (int c = 0; c < int(truth.cameras.size()); ++c) {
    for (int l = 0; l < int(truth.lights.size()); ++l) {
      Photo photo;
      photo.camera = truth.cameras[c].name;
      photo.light = truth.lights[l].name;
      photo.camera_index = c;
      photo.light_index = l;
      photo.image = tracer.Render(c, l, options);
      for (float& v : photo.image.pixels) v = static_cast<float>(v * scale);
      photo.mask = SphereMask(truth.cameras[c]);
      scene->images.push_back(std::move(photo));
    }
  }
}

TEST(GridSearchPhaseTest, MeanCosineIsTheGridAnisotropy) {
  for (double g : {-0.85, -0.5, 0.0, 0.3, 0.85, 0.9, 0.95}) {
    const TwoLobePhase p = GridSearchPhase(Rgb::Constant(g));
    EXPECT_NEAR(TwoLobeMeanCosine(p)[0], g, 1e-12) << g;
    EXPECT_LT(std::abs(p.g1[0]), 0.97);
    EXPECT_LT(std::abs(p.g2[0]), 0.97);
    EXPECT_LE(p.g2[0], g);  // both lobes near g: no lobe much sharper than HG(g)
    EXPECT_LE(p.g1[0], g + 0.012);
    EXPECT_GT(p.beta[0], 0.0);
    EXPECT_LT(p.beta[0], 1.0);
    // The two lobes differ, so the optimiser can tell their gradients apart.
    EXPECT_GT(p.g1[0] - p.g2[0], 0.1);
  }
}

TEST(GridSearchShapeTest, DefaultGridHasAbout50000Points) {
  GridSearchOptions options;
  int d, g, a;
  GridSearchShape(options, &d, &g, &a);
  EXPECT_EQ(d, 15);
  EXPECT_EQ(g, 7);
  EXPECT_EQ(a, 476);
  EXPECT_LE(d * g * a, 50000);
  EXPECT_GT(d * g * (a + 1), 50000);

  const std::vector<double> s = GridSearchDensities(5, 0.05, 20);
  EXPECT_DOUBLE_EQ(s.front(), 0.05);
  EXPECT_NEAR(s.back(), 20, 1e-12);
  EXPECT_NEAR(s[2], std::sqrt(0.05 * 20), 1e-12);  // log spacing
  const std::vector<double> al = GridSearchAlbedos(3, 0.3, 0.9999);
  EXPECT_NEAR(al.front(), 0.3, 1e-12);
  EXPECT_NEAR(al.back(), 0.9999, 1e-12);
  // Uniform in kappa = -log10(1 - albedo).
  EXPECT_NEAR(-std::log10(1 - al[1]), 0.5 * (-std::log10(0.7) + 4.0), 1e-9);
}

// The premise of the search: with Russian roulette off and max_depth = max_order, the paths at
// albedo 1 and at albedo α are the same for a seed, and Σ_k bin_k α^k is the direct render.
TEST(GridSearchTest, AlbedoPolynomialReproducesDirectRender) {
  const Rgb albedo(0.95, 0.85, 0.7);
  const Medium truth = testing::MakeMedium(Rgb(0.8, 1.5, 3.0), albedo, 0.5, 0.0, 1.0);
  Scene direct = MakeSphereScene(truth);
  Medium white = truth;
  white.albedo = Rgb::Ones();
  Scene binned = MakeSphereScene(white);

  constexpr int kOrder = 24;
  RenderOptions options;
  options.spp = 4;
  options.seed = 7;
  options.max_depth = kOrder;
  options.roulette_depth = 1000;
  const VolumePathTracer direct_tracer(direct), binned_tracer(binned);
  const std::vector<Rgb> image = direct_tracer.RenderRadiance(1, 2, options);
  const auto bins = binned_tracer.RenderAlbedoPowers(1, 2, kOrder, options);
  ASSERT_EQ(bins.size(), image.size());
  int lit = 0, multiple = 0;
  for (size_t p = 0; p < image.size(); ++p) {
    Rgb poly = Rgb::Zero();
    for (int k = kOrder; k >= 0; --k) poly = poly * albedo + bins[p][k];
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(poly[c], image[p][c], 1e-10 * std::abs(image[p][c]) + 1e-300) << p << " " << c;
    }
    if (image[p][0] > 0) ++lit;
    for (int k = 2; k <= kOrder; ++k) multiple += (bins[p][k] > 0).any();
  }
  // Not vacuous: the view sees the lit sphere, with multiple scattering.
  EXPECT_GT(lit, 50);
  EXPECT_GT(multiple, 500);
}

// Scale invariance and thread independence, exactly: photos times 1.7 give the same point and
// error, and a scale 1.7 times larger.
TEST(GridSearchTest, ScaleInvariantAndThreadIndependent) {
  const Medium truth = testing::MakeMedium(Rgb(0.8, 1.5, 3.0), Rgb(0.95, 0.85, 0.7), 0.5, 0.0, 1.0);
  Scene a = MakeSphereScene(truth), b = MakeSphereScene(truth);
  AddPhotos(a, 1.0, 8, &a);
  AddPhotos(b, 1.7, 8, &b);
  GridSearchOptions options;
  options.densities = 3;
  options.anisotropies = 2;
  options.total_points = 3 * 2 * 40;
  options.sigma_min = 0.5;
  options.sigma_max = 4;
  options.spp = 2;
  options.max_photos = 3;
  int progress_calls = 0, last_done = 0, last_total = 0;
  options.progress = [&](int done, int total) {
    ++progress_calls;
    EXPECT_GT(done, last_done);
    last_done = done;
    last_total = total;
  };
  options.threads = 1;
  GridSearchResult ra, rb;
  std::string error;
  ASSERT_TRUE(GridSearchInitialization(a, options, &ra, &error)) << error;
  EXPECT_EQ(last_done, 3 * 2 * 3);
  EXPECT_EQ(last_total, 3 * 2 * 3);
  EXPECT_GT(progress_calls, 0);
  options.progress = nullptr;
  options.threads = 2;
  ASSERT_TRUE(GridSearchInitialization(b, options, &rb, &error)) << error;

  EXPECT_EQ(ra.points, 240);
  EXPECT_EQ(ra.renders, 18);
  ASSERT_EQ(ra.photos.size(), 3u);
  EXPECT_EQ(ra.photos, (std::vector<int>{1, 4, 6}));  // evenly spread over 8
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(ra.albedo[c], rb.albedo[c]);
    EXPECT_EQ(ra.sigma_t[c], rb.sigma_t[c]);
    EXPECT_EQ(ra.g[c], rb.g[c]);
    EXPECT_NEAR(ra.error[c], rb.error[c], 1e-6);
    EXPECT_NEAR(rb.scale[c] / ra.scale[c], 1.7, 1e-6);
    EXPECT_GT(ra.error[c], 0.0);
    EXPECT_LT(ra.error[c], 1.0);
  }
}

// The scale-invariant error of `scene` (its own media) against its photos, per channel, from
// independent direct renders at the real albedo (not the polynomial): two halves of `spp`
// samples as in the search, so render noise does not bias it. Also a jackknife standard error
// over the photos (independent renders of independent photos).
struct DirectError {
  Rgb error, standard_error;
};
DirectError MeasureError(const Scene& scene, int spp) {
  const VolumePathTracer tracer(scene);
  const int n = static_cast<int>(scene.images.size());
  // Per photo, per channel: Σ C_a r, Σ C_b r, Σ C_a C_b, Σ r².
  std::vector<std::array<Rgb, 4>> sums(n, {Rgb::Zero(), Rgb::Zero(), Rgb::Zero(), Rgb::Zero()});
  for (int i = 0; i < n; ++i) {
    const Photo& photo = scene.images[i];
    RenderOptions a, b;
    a.spp = b.spp = spp / 2;
    a.seed = 1001;
    b.seed = 2002;
    const std::vector<Rgb> ca = tracer.RenderRadiance(photo.camera_index, photo.light_index, a);
    const std::vector<Rgb> cb = tracer.RenderRadiance(photo.camera_index, photo.light_index, b);
    for (int y = 0; y < photo.image.height; ++y) {
      for (int x = 0; x < photo.image.width; ++x) {
        if (photo.mask.at(x, y, 0) == 0) continue;
        const size_t p = size_t(y) * photo.image.width + x;
        const Rgb r(photo.image.at(x, y, 0), photo.image.at(x, y, 1), photo.image.at(x, y, 2));
        sums[i][0] += ca[p] * r;
        sums[i][1] += cb[p] * r;
        sums[i][2] += ca[p] * cb[p];
        sums[i][3] += r * r;
      }
    }
  }
  auto error_without = [&](int skip) {
    std::array<Rgb, 4> t = {Rgb::Zero(), Rgb::Zero(), Rgb::Zero(), Rgb::Zero()};
    for (int i = 0; i < n; ++i) {
      if (i == skip) continue;
      for (int j = 0; j < 4; ++j) t[j] += sums[i][j];
    }
    return Rgb(1.0 - t[0] * t[1] / (t[2] * t[3]));
  };
  DirectError e;
  e.error = error_without(-1);
  Rgb mean = Rgb::Zero(), sq = Rgb::Zero();
  for (int i = 0; i < n; ++i) mean += error_without(i) / n;
  for (int i = 0; i < n; ++i) sq += (error_without(i) - mean).square();
  e.standard_error = (sq * (n - 1.0) / n).sqrt();
  return e;
}

// Recovery: photos of a known homogeneous tooth (times an unknown 1.7). Under scale
// invariance the density is what the photos pin down (the translucency across views and
// lights); the albedo of an optically thin sphere mostly sets the brightness, which the scale
// absorbs, so it is identified only weakly. The test asserts both facts: the density lands
// within two grid cells, and the point found (albedo included) fits the photos as well as the
// truth does, in a direct render at its real albedo, within three standard errors. The
// truth's g and two of its densities fall between grid nodes.
TEST(GridSearchTest, RecoversHomogeneousMedium) {
  const Rgb sigma_t(0.8, 1.5, 3.0), albedo(0.95, 0.85, 0.7);
  Medium truth;
  truth.sigma_t = sigma_t;
  truth.albedo = albedo;
  truth.phase = GridSearchPhase(Rgb::Constant(0.5));
  Scene scene = MakeSphereScene(truth);
  AddPhotos(scene, 1.7, 64, &scene);
  // The solver starts from something else entirely; the search must not read it.
  Scene start = scene;
  for (Tooth& t : start.teeth) {
    t.enamel = testing::MakeMedium(Rgb::Constant(10), Rgb::Constant(0.5));
    t.dentin = t.enamel;
  }

  GridSearchOptions options;
  options.densities = 8;
  options.anisotropies = 4;
  options.total_points = 8 * 4 * 16;
  options.sigma_min = 0.2;
  options.sigma_max = 12.8;
  options.g_min = 0.0;
  options.g_max = 0.9;
  options.spp = 8;
  options.max_photos = 8;
  GridSearchResult result;
  std::string error;
  ASSERT_TRUE(GridSearchInitialization(start, options, &result, &error)) << error;
  EXPECT_EQ(result.points, 8 * 4 * 16);
  std::printf(
      "grid search: %d points, %d renders, %.2f s; sigma_t %g %g %g albedo %g %g %g g %g "
      "%g %g error %g %g %g scale %g %g %g\n",
      result.points, result.renders, result.seconds, result.sigma_t[0], result.sigma_t[1],
      result.sigma_t[2], result.albedo[0], result.albedo[1], result.albedo[2], result.g[0],
      result.g[1], result.g[2], result.error[0], result.error[1], result.error[2], result.scale[0],
      result.scale[1], result.scale[2]);

  const double log_cell = std::log(12.8 / 0.2) / 7;
  for (int c = 0; c < 3; ++c) {
    EXPECT_LE(std::abs(std::log(result.sigma_t[c] / sigma_t[c])), 2 * log_cell)
        << "channel " << c << " sigma_t " << result.sigma_t[c];
  }

  ApplyGridSearchResult(result, &start);
  for (const Tooth& t : start.teeth) {
    for (const Medium* m : {&t.enamel, &t.dentin}) {
      EXPECT_TRUE((m->sigma_t == result.sigma_t).all());
      EXPECT_TRUE((m->albedo == result.albedo).all());
      EXPECT_TRUE(((TwoLobeMeanCosine(m->phase) - result.g).abs() < 1e-12).all());
    }
  }
  // Channels are independent, so one chromatic render of the applied result measures each
  // channel's own point.
  const DirectError found = MeasureError(start, 32);
  const DirectError best = MeasureError(scene, 32);
  Scene far = scene;  // a clearly wrong homogeneous tooth, for scale
  for (Tooth& t : far.teeth)
    t.enamel = t.dentin = testing::MakeMedium(Rgb::Constant(10), Rgb::Constant(0.5));
  const DirectError wrong = MeasureError(far, 32);
  for (int c = 0; c < 3; ++c) {
    std::printf("channel %d: direct error found %.5f truth %.5f (se %.5f, %.5f) wrong %.5f\n", c,
                found.error[c], best.error[c], found.standard_error[c], best.standard_error[c],
                wrong.error[c]);
    const double se = std::hypot(found.standard_error[c], best.standard_error[c]);
    EXPECT_LE(found.error[c], best.error[c] + 3 * se) << "channel " << c;
    EXPECT_GT(wrong.error[c], best.error[c] + 3 * se) << "channel " << c;  // not vacuous
  }
}

TEST(GridSearchTest, RejectsScenesItCannotSearch) {
  Scene scene = MakeSphereScene(testing::MakeMedium(Rgb::Ones(), Rgb::Constant(0.9)));
  GridSearchOptions options;
  GridSearchResult result;
  std::string error;
  EXPECT_FALSE(GridSearchInitialization(scene, options, &result, &error));
  EXPECT_NE(error.find("no photo"), std::string::npos) << error;

  Photo photo;
  photo.camera_index = 0;
  photo.light_index = 0;
  photo.file = "photos/front_L0.exr";
  photo.image = Image(12, 24, 3);  // not the camera's 24x24
  scene.images.push_back(photo);
  EXPECT_FALSE(GridSearchInitialization(scene, options, &result, &error));
  EXPECT_NE(error.find("photos/front_L0.exr"), std::string::npos) << error;

  options.sigma_min = 0;
  EXPECT_FALSE(GridSearchInitialization(scene, options, &result, &error));
  EXPECT_NE(error.find("sigma_min"), std::string::npos) << error;
}

}  // namespace
}  // namespace ivory
