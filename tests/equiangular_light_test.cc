// The image pass's light connections by equiangular MIS (RenderOptions::equiangular_light)
// against one connection from every scattering vertex, on scenes with chromatic media in both
// regions of a tooth, dielectric boundaries and multiple scattering: the same expected image
// (z-scores of the difference of means over independent seeds, both with independent numbers)
// and a smaller spread, which is what the MIS is for. Single scattering against its exact line
// integral: tests/render_analytic_test.cc (which renders with the default, MIS on).
#include <gtest/gtest.h>

#include <cstdio>
#include <vector>

#include "render/volume_path_tracer.h"
#include "tests/sample_statistics.h"
#include "tests/test_scenes.h"

namespace ivory {
namespace {

using testing::Agreement;
using testing::Compare;
using testing::Measure;
using testing::Spread;

std::vector<double> Pixels(const std::vector<Rgb>& image) {
  std::vector<double> v;
  for (const Rgb& p : image) {
    for (int c = 0; c < 3; ++c) v.push_back(p[c]);
  }
  return v;
}

struct Outcome {
  Agreement agreement;
  double variance_ratio = 0;  // summed pixel variance, MIS / vertex connections
};

Outcome CompareConnections(const Scene& scene, bool beauty, int renders) {
  VolumePathTracer tracer(scene);
  auto image = [&tracer, beauty](bool equiangular) {
    return [&tracer, beauty, equiangular](uint64_t seed) {
      RenderOptions o;
      o.spp = 8;
      o.max_depth = 32;
      o.seed = seed;
      o.stratified = false;  // standard errors from the spread (tests/test_scenes.h)
      o.beauty = beauty;
      o.equiangular_light = equiangular;
      return Pixels(tracer.RenderRadiance(0, 0, o));
    };
  };
  // Seeds of the two sets differ: the renders are independent of each other.
  const Spread mis = Measure(renders, 1, image(true));
  const Spread vertex = Measure(renders, 50001, image(false));
  Outcome out;
  out.agreement = Compare(mis, vertex);
  double var_mis = 0, var_vertex = 0;
  for (size_t i = 0; i < mis.se.size(); ++i) {
    var_mis += mis.se[i] * mis.se[i];
    var_vertex += vertex.se[i] * vertex.se[i];
  }
  out.variance_ratio = var_mis / var_vertex;
  std::printf("%d entries, mean z^2 %.3f, max |z| %.2f; summed pixel variance MIS / vertex %.3f\n",
              out.agreement.entries, out.agreement.mean_z2, out.agreement.max_abs_z,
              out.variance_ratio);
  return out;
}

// The smoke scene (enamel σt 1.0–1.5, dentin 3–4 /mm, albedo 0.8–0.99) with its light moved
// close to the tooth, where the equiangular density is far from uniform along a segment.
Scene NearLightScene() {
  Scene scene = testing::LitSphereToothScene();
  scene.lights[0].position = {3, -6, 9};
  scene.lights[0].intensity = Rgb::Constant(300);
  return scene;
}

TEST(EquiangularLightTest, SameExpectedImageAndLowerSpread) {
  for (const bool near : {false, true}) {
    SCOPED_TRACE(near ? "light near the tooth" : "light far from the tooth");
    const Outcome o =
        CompareConnections(near ? NearLightScene() : testing::LitSphereToothScene(), false, 64);
    ASSERT_GT(o.agreement.entries, 500);
    // 24 x 16 x 3 entries: a correct pair exceeds 5 with probability ~1e-3 over all of them (t
    // with 126 degrees of freedom); mean z^2 is ~1 (sd ~0.1).
    EXPECT_LT(o.agreement.max_abs_z, 5.0);
    EXPECT_LT(o.agreement.mean_z2, 1.5);
    EXPECT_GT(o.agreement.mean_z2, 0.6);
    // Every medium segment now connects once (measured 0.6–0.8 of the vertex connections'
    // variance on these scenes; the ratio's standard error is ~0.02).
    EXPECT_LT(o.variance_ratio, 0.9);
  }
}

TEST(EquiangularLightTest, BeautyPassSameExpectedImage) {
  const Outcome o = CompareConnections(testing::LitSphereToothScene(), true, 48);
  ASSERT_GT(o.agreement.entries, 500);
  EXPECT_LT(o.agreement.max_abs_z, 5.0);
  EXPECT_LT(o.agreement.mean_z2, 1.5);
  EXPECT_GT(o.agreement.mean_z2, 0.6);
}

}  // namespace
}  // namespace ivory
