// The standard errors of solver/parameter_covariance.h: calibrated against the actual scatter of
// the least-squares estimate over independent noisy photo sets, and infinite for a parameter
// the images do not depend on.
#include "solver/parameter_covariance.h"

#include <gtest/gtest.h>

#include <cmath>

#include "data/scene_parameters.h"
#include "render/volume_path_tracer.h"
#include "tests/test_scenes.h"

namespace ivory {
namespace {

using testing::AddPointLights;
using testing::LookAtCamera;
using testing::MakeMedium;
using testing::MakeSphereTooth;

constexpr int kPhotoSpp = 4;

// A sphere tooth, one 12x12 camera, two lights. beta = 1 in both media: the second lobe has
// weight 0, so g2 changes no image.
Scene MakeScene() {
  Scene scene;
  scene.render.max_depth = 8;
  scene.cameras.push_back(LookAtCamera("c", {0, 0, 40}, 12, 12, 90));
  AddPointLights({{30, 10, 40}, {-20, -10, 40}}, 2e4, &scene);
  const Medium m = MakeMedium(Rgb(0.8, 1.2, 1.8), Rgb(0.9, 0.85, 0.8), 0.5, -0.2, 1.0);
  scene.teeth.push_back(MakeSphereTooth(3.0, 1.5, m, m, 2));
  for (int i = 0; i < 2; ++i) {
    Photo p;
    p.camera = "c";
    p.light = scene.lights[i].name;
    p.camera_index = 0;
    p.light_index = i;
    scene.images.push_back(p);
  }
  return scene;
}

// The photos: renders of the scene at kPhotoSpp with the given seed.
void RenderPhotos(uint64_t seed, Scene* scene) {
  const VolumePathTracer tracer(*scene);
  RenderOptions r;
  r.spp = kPhotoSpp;
  r.seed = seed;
  for (size_t i = 0; i < scene->images.size(); ++i) {
    scene->images[i].image = tracer.Render(0, static_cast<int>(i), r);
  }
}

std::vector<bool> FreeOnly(const ParameterLayout& layout, const std::vector<int>& indices) {
  std::vector<bool> free(layout.size(), false);
  for (int i : indices) free[i] = true;
  return free;
}

TEST(ParameterCovarianceTest, StandardErrorMatchesTheScatterOfTheEstimate) {
  Scene scene = MakeScene();
  RenderPhotos(1, &scene);
  const ParameterLayout layout = LayoutOf(scene);
  const int albedo = layout.ToothMedium(0, false, MediumParameter::kAlbedo);
  ParameterCovarianceOptions options;
  options.photo_spp = kPhotoSpp;
  options.jacobian_spp = 256;
  options.variance_renders = 8;
  options.variance_spp = 16;
  options.threads = 2;
  ParameterCovariance cov;
  std::string error;
  ASSERT_TRUE(
      EstimateParameterCovariance(scene, {0, 1}, FreeOnly(layout, {albedo}), options, &cov, &error))
      << error;
  ASSERT_EQ(cov.parameters.size(), 1u);
  ASSERT_TRUE(cov.identified[0]);
  const double predicted = cov.standard_error[0];
  ASSERT_GT(predicted, 0);

  // The Gauss-Newton estimate from photo set k, linearised at the truth: x̂_k - x* =
  // Σ J·(P_k - C̄) / Σ J·J. Its spread over independent photo sets is the standard error; the
  // constant C̄ and the (fixed) noise of J do not change the spread.
  const VolumePathTracer tracer(scene);
  RenderOptions jr;
  jr.spp = 1024;
  jr.seed = 99;
  std::vector<Eigen::VectorXd> j;
  double jj = 0;
  for (int i = 0; i < 2; ++i) {
    j.push_back(tracer.RenderJacobian(0, i, layout, jr, GradientPassOptions()).col(albedo));
    jj += j.back().squaredNorm();
  }
  constexpr int kSets = 48;
  double sum = 0, sum2 = 0;
  for (int k = 0; k < kSets; ++k) {
    RenderOptions pr;
    pr.spp = kPhotoSpp;
    pr.seed = 1000 + k;
    double jp = 0;
    for (int i = 0; i < 2; ++i) {
      const std::vector<Rgb> photo = tracer.RenderRadiance(0, i, pr);
      for (size_t p = 0; p < photo.size(); ++p) {
        for (int c = 0; c < 3; ++c) jp += j[i][3 * p + c] * photo[p][c];
      }
    }
    const double estimate = jp / jj;
    sum += estimate;
    sum2 += estimate * estimate;
  }
  const double mean = sum / kSets;
  const double empirical = std::sqrt((sum2 - kSets * mean * mean) / (kSets - 1));
  // The sample SD of 48 draws has a relative standard error of 1/sqrt(2 * 47) = 10 %: 3 SE.
  EXPECT_NEAR(predicted / empirical, 1.0, 0.31)
      << "predicted " << predicted << ", empirical " << empirical;
  // More photo samples: the error falls as 1/sqrt(spp).
  ParameterCovariance cov4;
  options.photo_spp = 4 * kPhotoSpp;
  ASSERT_TRUE(EstimateParameterCovariance(scene, {0, 1}, FreeOnly(layout, {albedo}), options, &cov4,
                                          &error));
  EXPECT_NEAR(cov4.standard_error[0], 0.5 * predicted, 1e-9 * predicted);
}

TEST(ParameterCovarianceTest, AParameterNoImageDependsOnIsNotIdentified) {
  Scene scene = MakeScene();
  RenderPhotos(2, &scene);
  const ParameterLayout layout = LayoutOf(scene);
  const int albedo = layout.ToothMedium(0, false, MediumParameter::kAlbedo);
  const int g2 = layout.ToothMedium(0, false, MediumParameter::kG2);
  ParameterCovarianceOptions options;
  options.photo_spp = kPhotoSpp;
  options.jacobian_spp = 32;
  options.threads = 2;
  ParameterCovariance cov;
  std::string error;
  ASSERT_TRUE(EstimateParameterCovariance(scene, {0, 1}, FreeOnly(layout, {albedo, albedo + 1, g2}),
                                          options, &cov, &error))
      << error;
  ASSERT_EQ(cov.parameters.size(), 3u);
  EXPECT_EQ(cov.names[2], "teeth[0].enamel.phase.g2[0]");
  EXPECT_FALSE(cov.identified[2]);
  EXPECT_TRUE(std::isinf(cov.standard_error[2]));
  EXPECT_EQ(cov.information_z[2], 0.0);
  for (int k = 0; k < 2; ++k) {
    EXPECT_TRUE(cov.identified[k]) << cov.names[k];
    EXPECT_GT(cov.information_z[k], 10) << cov.names[k];
    EXPECT_TRUE(std::isfinite(cov.relative_error[k]));
    EXPECT_LT(cov.relative_error[k], 0.5);
  }
  // Nothing free: an error, not a crash.
  EXPECT_FALSE(
      EstimateParameterCovariance(scene, {0, 1}, FreeOnly(layout, {}), options, &cov, &error));
  EXPECT_NE(error.find("no free parameters"), std::string::npos) << error;
}

}  // namespace
}  // namespace ivory
