// Analytic correctness of the volumetric path tracer (ARCHITECTURE.md §3–§4): renders of small
// scenes against expected pixel values computed independently of the renderer (the double-
// precision reference ray caster of tests/test_scenes.h on the same meshes, with its own Fresnel
// and phase functions), with tolerances from standard errors measured over independent renders
// plus computed quadrature error bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "model/constants.h"
#include "model/fresnel.h"
#include "render/renderer.h"
#include "tests/test_scenes.h"

namespace ivory {
namespace {

using testing::ComputePixelReference;
using testing::LookAtCamera;
using testing::MakeBox;
using testing::MakeMedium;
using testing::MakeSphereTooth;
using testing::MeasureRenders;
using testing::PixelReference;
using testing::ReferenceComparison;
using testing::ReferenceFresnel;
using testing::ReferenceKind;
using testing::ReferenceScene;
using testing::RenderStatistics;

// Standard errors come from the spread of kRenders independent renders of kSpp samples each:
// with 63 degrees of freedom a 4.5 SE threshold fails a correct cell with probability ~3e-5.
constexpr int kRenders = 64;
constexpr int kSpp = 32;

constexpr double kInf = std::numeric_limits<double>::infinity();

void Report(const char* name, const ReferenceComparison& r) {
  std::printf(
      "%s: %d cells with SE > 0, max |z| %.2f, mean z^2 %.3f, global z (%.2f, %.2f, %.2f), "
      "max bound/SE %.3f\n",
      name, r.cells, r.max_abs_z, r.mean_z2, r.global_z[0], r.global_z[1], r.global_z[2],
      r.max_bound_over_se);
}

void ExpectAgreement(const char* name, const ReferenceComparison& r) {
  Report(name, r);
  EXPECT_EQ(r.failed_cells, 0) << r.failures;
  EXPECT_TRUE(r.global_ok) << "global z " << r.global_z.transpose();
  // With correct SEs the mean of z² is about 1 (t with 63 dof: 1.03; sd ~0.1 over ~300 cells).
  EXPECT_LT(r.mean_z2, 2.0);
  EXPECT_GT(r.cells, 100);
}

// ---- 1. An absorbing tooth in front of a Lambertian backdrop, max_depth = 1.
//
// Every medium has albedo 0, so a volume vertex carries weight 0 and ends the path (it is the
// one scattering vertex max_depth allows): the pixel is exactly the light connection at the first
// diffuse hit, summed over the tree of Fresnel branches at the enamel (reflect F, transmit
// (1 - F) a, expected transmittance e^{-σ t} per segment, internal reflections included),
// A/π max(0, n·ωl) T_shadow I / r², T_shadow the straight shadow segment's product of
// (1 - F) a e^{-σ chord} (ReferenceScene::ExpectedFirstDiffuseRadiance).
Scene AbsorbingToothScene() {
  Scene scene;
  scene.cameras.push_back(LookAtCamera("c", {0, 0, 40}, 12, 8, 36));
  PointLight light;
  light.name = "L";
  light.position = {4, -3, 40};
  light.intensity = Rgb::Constant(1e4);
  scene.lights.push_back(light);
  const Medium absorbing = MakeMedium(Rgb(0.2, 0.4, 0.8), Rgb::Zero());
  // The same σt in dentin: the index-matched dentin crossing must change nothing.
  scene.teeth.push_back(MakeSphereTooth(4, 2, absorbing, absorbing));
  scene.teeth[0].surface.eta = 1.631;
  scene.teeth[0].surface.absorption = Rgb(0.9, 0.8, 0.7);
  DiffuseObject backdrop;
  backdrop.name = "backdrop";
  backdrop.albedo = Rgb(0.6, 0.5, 0.4);
  backdrop.mesh = MakeBox({-60, -60, -30}, {60, 60, -20});
  scene.diffuse.push_back(backdrop);
  return scene;
}

TEST(RenderAnalyticTest, AbsorbingToothBeforeLambertianBackdropMatchesFresnelBranchSum) {
  const Scene scene = AbsorbingToothScene();
  std::string error;
  auto renderer = Renderer::Create(scene, &error);
  ASSERT_TRUE(renderer) << error;
  RenderOptions options;
  options.stratified = false;  // independent numbers: see MeasureRenders
  options.spp = kSpp;
  options.max_depth = 1;
  const RenderStatistics stats = MeasureRenders(
      [&](uint64_t seed) {
        RenderOptions o = options;
        o.seed = seed;
        return renderer->Render(0, 0, o);
      },
      kRenders, 1001);

  const ReferenceScene ref(scene);
  const PointLight& light = scene.lights[0];
  const PixelReference reference = ComputePixelReference(
      scene.cameras[0], 32,
      [&](const Eigen::Vector3d& o, const Eigen::Vector3d& d, bool, Rgb* neglected) {
        return ref.ExpectedFirstDiffuseRadiance(o, d, light, neglected);
      });

  // The scene must exercise what it is meant to: pixels through the tooth, pixels beside it,
  // and the tooth's shadow on the backdrop.
  int through = 0, clear = 0, shadowed = 0;
  const Eigen::Vector3d eye = testing::ReferenceCameraCenter(scene.cameras[0]);
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 12; ++x) {
      const Eigen::Vector3d d = testing::ReferenceCameraRay(scene.cameras[0], x + 0.5, y + 0.5);
      ReferenceScene::Hit h;
      ASSERT_TRUE(ref.Nearest(eye, d, kInf, -1, -1, &h));
      if (ref.kind(h.geometry) == ReferenceKind::kEnamel) {
        ++through;
        continue;
      }
      const Eigen::Vector3d p = eye + h.t * d;
      const Rgb tl =
          ref.Transmittance(p, (light.position - p).normalized(), (light.position - p).norm(),
                            ref.EmptyState(), h.geometry, h.triangle);
      (tl[0] < 1 ? shadowed : clear)++;
    }
  }
  EXPECT_GT(through, 10);
  EXPECT_GT(clear, 10);
  EXPECT_GT(shadowed, 3);

  ExpectAgreement("absorbing tooth", CompareToReference(stats, reference));
}

// ---- 2. Single scattering in an optically thin tooth, max_depth = 1, η = 1 (no Fresnel).
//
// Enamel and dentin are one medium, so the sigmoid blend cannot matter. With F = 0 and a = 1
// the camera ray goes straight through; the pixel is
//   L = ∫_0^chord e^{-σ t} σ α fp(μ(t)) e^{-σ s(t)} I / r(t)² dt,
// s(t) the shadow chord from the point to the light, μ = ω · ωl. The chord is integrated by
// composite 8-point Gauss–Legendre (the integrand has kinks where s(t)'s exit triangle changes).
constexpr double kGaussX[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
                               0.9602898564975363};
constexpr double kGaussW[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                               0.1012285362903763};

double ReferenceHg(double mu, double g) {
  return (1 - g * g) / (4 * kPi * std::pow(1 + g * g - 2 * g * mu, 1.5));
}

Rgb SingleScatterRadiance(const ReferenceScene& ref, const PointLight& light,
                          const Eigen::Vector3d& origin, const Eigen::Vector3d& d, int panels) {
  ReferenceScene::State state = ref.EmptyState();
  Rgb weight = Rgb::Ones(), radiance = Rgb::Zero();
  Eigen::Vector3d p = origin;
  int skip_geometry = -1, skip_triangle = -1;
  for (int event = 0; event < 1000; ++event) {
    ReferenceScene::Hit h;
    const bool found = ref.Nearest(p, d, kInf, skip_geometry, skip_triangle, &h);
    if (!found) break;
    const int region = ref.Resolve(state);
    if (region >= 0) {
      const Medium& m = ref.MediumOf(region);
      const double panel = h.t / panels;
      for (int k = 0; k < panels; ++k) {
        for (int i = 0; i < 8; ++i) {
          const double t = (k + 0.5) * panel + (i < 4 ? -1 : 1) * kGaussX[i % 4] * panel / 2;
          const double w = kGaussW[i % 4] * panel / 2;
          const Eigen::Vector3d x = p + t * d;
          Eigen::Vector3d wl = light.position - x;
          const double r = wl.norm();
          wl /= r;
          const double mu = d.dot(wl);
          Rgb fp;
          for (int c = 0; c < 3; ++c) {
            fp[c] = m.phase.beta[c] * ReferenceHg(mu, m.phase.g1[c]) +
                    (1 - m.phase.beta[c]) * ReferenceHg(mu, m.phase.g2[c]);
          }
          const Rgb ts = ref.Transmittance(x, wl, r, state);
          radiance += w * weight * (-m.sigma_t * t).exp() * m.sigma_t * m.albedo * fp * ts *
                      light.intensity / (r * r);
        }
      }
      weight *= (-m.sigma_t * h.t).exp();
    }
    const double cos_dn = d.dot(h.normal);
    ReferenceScene::State next = state;
    next[h.geometry] = cos_dn < 0;
    if (ref.Resolve(next) != region && ref.kind(h.geometry) != ReferenceKind::kDentin) {
      const Surface& s = ref.SurfaceOf(h.geometry);
      // A reflected branch is not followed: the scene must have F = 0.
      EXPECT_EQ(ReferenceFresnel(cos_dn, s.eta), 0.0);
      weight *= s.absorption;
    }
    state = next;
    p += h.t * d;
    skip_geometry = h.geometry;
    skip_triangle = h.triangle;
  }
  return radiance;
}

TEST(RenderAnalyticTest, FresnelIsExactlyZeroForIndexOne) {
  for (double c : {0.0, 1e-9, 0.3, 0.7, 1.0}) EXPECT_EQ(FresnelDielectric(c, 1.0), 0.0) << c;
}

TEST(RenderAnalyticTest, SingleScatteringInThinToothMatchesLineIntegral) {
  Scene scene;
  scene.cameras.push_back(LookAtCamera("c", {0, 0, 40}, 12, 8, 48));
  PointLight light;
  light.name = "L";
  light.position = {20, -30, 30};
  light.intensity = Rgb::Constant(2e4);
  scene.lights.push_back(light);
  const Medium m = MakeMedium(Rgb(0.05, 0.08, 0.12), Rgb(0.8, 0.7, 0.9), 0.5, -0.2, 0.7);
  scene.teeth.push_back(MakeSphereTooth(4, 2, m, m));
  scene.teeth[0].surface.eta = 1.0;
  scene.teeth[0].surface.absorption = Rgb::Ones();

  std::string error;
  auto renderer = Renderer::Create(scene, &error);
  ASSERT_TRUE(renderer) << error;
  RenderOptions options;
  options.stratified = false;  // independent numbers: see MeasureRenders
  options.spp = kSpp;
  options.max_depth = 1;
  const RenderStatistics stats = MeasureRenders(
      [&](uint64_t seed) {
        RenderOptions o = options;
        o.seed = seed;
        return renderer->Render(0, 0, o);
      },
      kRenders, 2001);

  const ReferenceScene ref(scene);
  const PixelReference reference = ComputePixelReference(
      scene.cameras[0], 12,
      [&](const Eigen::Vector3d& o, const Eigen::Vector3d& d, bool fine, Rgb*) {
        return SingleScatterRadiance(ref, light, o, d, fine ? 8 : 4);
      });
  // Pixels that miss the tooth are exactly black in both.
  int black = 0;
  for (size_t i = 0; i < stats.mean.size(); ++i) {
    if (reference.value[i] == 0) {
      ++black;
      EXPECT_EQ(stats.mean[i], 0.0) << i;
    }
  }
  EXPECT_GT(black, 0);
  ExpectAgreement("single scattering", CompareToReference(stats, reference));
}

// ---- 4. The beauty pass (GGX highlights) is bit-identical for any thread count.
TEST(RenderAnalyticTest, BeautyRenderIsBitIdenticalForOneAndTwoThreads) {
  Scene scene;
  // 40 x 24 pixels: six 16-pixel tiles, so two threads really split the work.
  scene.cameras.push_back(LookAtCamera("c", {0, 0, 40}, 40, 24, 90));
  PointLight light;
  light.name = "L";
  light.position = {10, -20, 40};
  light.intensity = Rgb::Constant(1e4);
  scene.lights.push_back(light);
  scene.teeth.push_back(MakeSphereTooth(4, 2, MakeMedium(Rgb(1.0, 1.2, 1.5), Rgb(0.99, 0.98, 0.97)),
                                        MakeMedium(Rgb(3, 3.5, 4), Rgb(0.95, 0.9, 0.8))));
  DiffuseObject backdrop;
  backdrop.name = "backdrop";
  backdrop.mesh = MakeBox({-60, -60, -30}, {60, 60, -20});
  scene.diffuse.push_back(backdrop);
  std::string error;
  auto renderer = Renderer::Create(scene, &error);
  ASSERT_TRUE(renderer) << error;
  RenderOptions options;
  options.stratified = false;  // independent numbers: see MeasureRenders
  options.spp = 4;
  options.max_depth = 16;
  options.beauty = true;
  options.threads = 1;
  const Image one = renderer->Render(0, 0, options);
  options.threads = 2;
  const Image two = renderer->Render(0, 0, options);
  EXPECT_EQ(one.pixels, two.pixels);
  // The image depends on the random streams (so the equality above is not trivial) and is lit.
  options.seed = 77;
  const Image other = renderer->Render(0, 0, options);
  EXPECT_NE(one.pixels, other.pixels);
  double sum = 0;
  for (float v : one.pixels) sum += v;
  EXPECT_GT(sum, 0);
}

}  // namespace
}  // namespace ivory
