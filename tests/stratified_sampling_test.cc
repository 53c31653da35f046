// Stratified pixel samples (PathSampler, RenderOptions::stratified) against independent ones on
// the same scene: the same expected image and the same expected gradient (z-scores of the
// difference of means over independent seeds), and a smaller spread of the image, which is
// what they are for. The estimator tests (render_analytic_test, gradient_statistics_test)
// check the independent renders against exact references and finite differences.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "data/scene_parameters.h"
#include "render/volume_path_tracer.h"
#include "tests/sample_statistics.h"
#include "tests/test_scenes.h"

namespace ivory {
namespace {

using testing::Agreement;
using testing::Compare;
using testing::LitSphereToothScene;
using testing::Measure;
using testing::Spread;

RenderOptions Options(bool stratified) {
  RenderOptions o;
  o.spp = 16;
  o.max_depth = 32;
  o.stratified = stratified;
  return o;
}

TEST(StratifiedSamplingTest, SameExpectedImageAndLowerSpread) {
  const Scene scene = LitSphereToothScene();
  VolumePathTracer tracer(scene);
  auto image = [&](bool stratified) {
    return [&tracer, stratified](uint64_t seed) {
      RenderOptions o = Options(stratified);
      o.seed = seed;
      std::vector<double> v;
      for (const Rgb& p : tracer.RenderRadiance(0, 0, o)) {
        for (int c = 0; c < 3; ++c) v.push_back(p[c]);
      }
      return v;
    };
  };
  // Seeds of the two sets differ: the renders are independent of each other.
  const Spread stratified = Measure(96, 1, image(true));
  const Spread independent = Measure(96, 10001, image(false));
  const Agreement a = Compare(stratified, independent);
  std::printf("image: %d entries, mean z^2 %.3f, max |z| %.2f\n", a.entries, a.mean_z2,
              a.max_abs_z);
  ASSERT_GT(a.entries, 500);
  // 24 x 16 x 3 entries: a correct pair exceeds 5 with probability ~1e-3 over all of them (t
  // with 190 degrees of freedom, heavy-tailed cells included); mean z^2 is ~1 (sd ~0.1).
  EXPECT_LT(a.max_abs_z, 5.0);
  EXPECT_LT(a.mean_z2, 1.5);
  EXPECT_GT(a.mean_z2, 0.6);
  // What stratification is for: the summed variance of the pixels falls (the pixel footprint,
  // the first flight and phase samples are stratified; measured 0.83 of the independent one on
  // this small scene without a backdrop; the ratio's standard error is ~0.01).
  double var_s = 0, var_i = 0;
  for (size_t i = 0; i < stratified.se.size(); ++i) {
    var_s += stratified.se[i] * stratified.se[i];
    var_i += independent.se[i] * independent.se[i];
  }
  std::printf("summed pixel variance, stratified / independent: %.3f\n", var_s / var_i);
  EXPECT_LT(var_s, 0.92 * var_i);
}

TEST(StratifiedSamplingTest, SameExpectedGradient) {
  const Scene scene = LitSphereToothScene();
  VolumePathTracer tracer(scene);
  const ParameterLayout layout = LayoutOf(scene);
  const std::vector<Rgb> adjoint(size_t(24) * 16, Rgb::Constant(1.0 / (3 * 24 * 16)));
  auto gradient = [&](bool stratified) {
    return [&, stratified](uint64_t seed) {
      RenderOptions o = Options(stratified);
      o.seed = seed;
      std::vector<double> g(layout.size(), 0.0);
      tracer.RenderGradient(0, 0, adjoint, layout, o, GradientPassOptions(), &g);
      return g;
    };
  };
  const Spread stratified = Measure(48, 1, gradient(true));
  const Spread independent = Measure(48, 20001, gradient(false));
  const Agreement a = Compare(stratified, independent);
  std::printf("gradient: %d parameters, mean z^2 %.3f, max |z| %.2f\n", a.entries, a.mean_z2,
              a.max_abs_z);
  ASSERT_GT(a.entries, 10);
  EXPECT_LT(a.max_abs_z, 4.5);
  EXPECT_LT(a.mean_z2, 2.0);
}

}  // namespace
}  // namespace ivory
