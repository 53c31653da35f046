// Media priority (ARCHITECTURE.md §3 "Regions"): where meshes overlap — a crown dipping into the
// gums — the medium is decided by dentin > enamel > gums > air, and a surface that does not
// change the current medium is passed through without an event.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "data/mesh.h"
#include "render/embree_scene.h"
#include "render/medium_state.h"
#include "render/renderer.h"
#include "render/volume_path_tracer.h"
#include "tests/test_scenes.h"

namespace ivory {
namespace {

using testing::ComputePixelReference;
using testing::LookAtCamera;
using testing::MakeBox;
using testing::MakeMedium;
using testing::MakeSphere;
using testing::MakeSphereTooth;
using testing::MeasureRenders;
using testing::PixelReference;
using testing::ReferenceComparison;
using testing::ReferenceScene;
using testing::RenderStatistics;

// Standard errors come from the spread of kRenders independent renders of kSpp samples each:
// with 63 degrees of freedom a 4.5 SE threshold fails a correct cell with probability ~3e-5.
constexpr int kRenders = 64;
constexpr int kSpp = 32;

// ---- (a) The resolver on explicit inside-sets.

Gums MakeGums(const TriangleMesh& mesh) {
  Gums g;
  g.name = "gums";
  g.mesh = mesh;
  g.medium = MakeMedium(Rgb(0.08, 0.5, 0.5), Rgb::Zero());
  g.surface.eta = 1.33;
  g.surface.absorption = Rgb(0.95, 0.6, 0.6);
  return g;
}

TEST(RenderPriorityTest, ResolverAppliesDentinOverEnamelOverGumsOverAir) {
  Scene scene;
  scene.teeth.push_back(MakeSphereTooth(4, 2, MakeMedium(Rgb::Ones(), Rgb::Ones()),
                                        MakeMedium(Rgb::Ones(), Rgb::Ones()), 1));
  scene.gums.push_back(MakeGums(MakeBox({-9, 1.5, -9}, {9, 9, 0.5})));
  DiffuseObject cavity;
  cavity.mesh = MakeBox({-60, -60, -30}, {60, 60, -20});
  scene.diffuse.push_back(cavity);
  const EmbreeScene embree(scene);
  const int enamel = embree.enamel_geometry(0), dentin = embree.dentin_geometry(0);
  ASSERT_EQ(embree.num_geometries(), 4);
  const int gums = 2, diffuse = 3;
  ASSERT_EQ(embree.info(gums).kind, SurfaceKind::kGums);
  const RegionResolver resolver(embree);
  for (int bits = 0; bits < 16; ++bits) {
    MediumState state;
    state.Set(enamel, bits & 1);
    state.Set(dentin, bits & 2);
    state.Set(gums, bits & 4);
    state.Set(diffuse, bits & 8);  // a diffuse surface is never a medium
    const Region r = resolver.Resolve(state);
    const RegionKind expected = (bits & 2)   ? RegionKind::kDentin
                                : (bits & 1) ? RegionKind::kEnamel
                                : (bits & 4) ? RegionKind::kGums
                                             : RegionKind::kAir;
    EXPECT_EQ(r.kind, expected) << "inside-set " << bits;
    EXPECT_EQ(r.object, expected == RegionKind::kAir ? -1 : 0) << "inside-set " << bits;
  }
}

// Beyond 64 geometries the inside-set spans two words; priority still beats geometry order.
TEST(RenderPriorityTest, ResolverPriorityHoldsAcrossStateWords) {
  Scene scene;
  const Medium m = MakeMedium(Rgb::Ones(), Rgb::Ones());
  for (int i = 0; i < 40; ++i) {
    Tooth t;
    t.name = "t" + std::to_string(i);
    t.enamel_mesh = MakeSphere(Eigen::Vector3d(10.0 * i, 0, 0), 4, 0);
    t.dentin_mesh = MakeSphere(Eigen::Vector3d(10.0 * i, 0, 0), 2, 0);
    t.enamel = t.dentin = m;
    scene.teeth.push_back(t);
  }
  scene.gums.push_back(MakeGums(MakeBox({-9, 1.5, -9}, {400, 9, 0.5})));
  scene.gums.push_back(MakeGums(MakeBox({-9, -9, -9}, {400, -1.5, 0.5})));
  const EmbreeScene embree(scene);
  ASSERT_EQ(embree.num_geometries(), 82);
  const RegionResolver resolver(embree);
  auto resolve = [&](std::vector<int> inside) {
    MediumState state;
    for (int g : inside) state.Set(g, true);
    return resolver.Resolve(state);
  };
  const int gums1 = 81;  // the second gums, in the second word
  EXPECT_EQ(resolve({gums1}), (Region{RegionKind::kGums, 1}));
  EXPECT_EQ(resolve({gums1, embree.enamel_geometry(39)}), (Region{RegionKind::kEnamel, 39}));
  EXPECT_EQ(resolve({embree.enamel_geometry(0), embree.dentin_geometry(39)}),
            (Region{RegionKind::kDentin, 39}));
  EXPECT_EQ(resolve({80, gums1}), (Region{RegionKind::kGums, 0}));  // same kind: lower index
  MediumState state;
  state.Set(gums1, true);
  state.Set(gums1, false);
  EXPECT_EQ(resolver.Resolve(state), Region{});
}

// ---- (b) Shadow rays: deterministic, so exact comparisons are possible.

// A tooth whose enamel and dentin differ, with a gums sphere lying entirely inside the enamel
// (and straddling the dentin), or a gums box cutting through the crown.
Scene ToothWithGums(const TriangleMesh* gums_mesh) {
  Scene scene;
  scene.cameras.push_back(LookAtCamera("c", {0, 0, 40}, 12, 8, 36));
  PointLight light;
  light.name = "L";
  light.position = {4, -3, 40};
  light.intensity = Rgb::Constant(1e4);
  scene.lights.push_back(light);
  // Moderate extinction: with albedo 0 a path survives a free flight with probability
  // mean_c e^{-σc t}, and the channel with the least extinction must not hinge on rare
  // survivors, or the spread of the renders would not estimate the standard error.
  scene.teeth.push_back(MakeSphereTooth(4, 2.5, MakeMedium(Rgb(0.1, 0.2, 0.3), Rgb::Zero()),
                                        MakeMedium(Rgb(0.25, 0.15, 0.1), Rgb::Zero())));
  scene.teeth[0].surface.eta = 1.631;
  scene.teeth[0].surface.absorption = Rgb(0.9, 0.8, 0.7);
  if (gums_mesh) scene.gums.push_back(MakeGums(*gums_mesh));
  DiffuseObject backdrop;
  backdrop.name = "backdrop";
  backdrop.albedo = Rgb(0.6, 0.5, 0.4);
  backdrop.mesh = MakeBox({-60, -60, -30}, {60, 60, -20});
  scene.diffuse.push_back(backdrop);
  return scene;
}

TriangleMesh GumsInsideEnamel() { return MakeSphere(Eigen::Vector3d(1, 0.5, 0), 2.5, 3); }
TriangleMesh GumsThroughCrown() { return MakeBox({-9, 1.5, -9}, {9, 9, 0.5}); }

// Shadow segments from points around the tooth through it, in a fixed pseudo-random pattern.
struct Segment {
  Eigen::Vector3d p, dir;
  double distance;
};
std::vector<Segment> SegmentsThroughTooth(int n) {
  std::vector<Segment> s;
  for (int i = 0; i < n; ++i) {
    // A Fibonacci spiral of starting points at radius 12, aimed at points inside radius 3.8.
    const double z = 1 - (2 * i + 1.0) / n, phi = 2.399963229728653 * i;
    const Eigen::Vector3d p = 12 * Eigen::Vector3d(std::sqrt(1 - z * z) * std::cos(phi),
                                                   std::sqrt(1 - z * z) * std::sin(phi), z);
    const Eigen::Vector3d aim(3.8 * std::sin(1.3 * i), 3.8 * std::cos(2.1 * i) * 0.7,
                              1.5 * std::sin(0.7 * i));
    s.push_back({p, (aim - p).normalized(), 24.0});
  }
  return s;
}

TEST(RenderPriorityTest, GumsInsideEnamelDoNotChangeShadowTransmittance) {
  const TriangleMesh gums_mesh = GumsInsideEnamel();
  const Scene with = ToothWithGums(&gums_mesh);
  Scene without = ToothWithGums(nullptr);
  without.diffuse.clear();
  Scene with_no_backdrop = with;
  with_no_backdrop.diffuse.clear();
  std::string why;
  ASSERT_TRUE(IsNestedInside(gums_mesh, with.teeth[0].enamel_mesh, &why)) << why;
  const VolumePathTracer a(with_no_backdrop), b(without);
  int through_gums = 0;
  for (const Segment& s : SegmentsThroughTooth(200)) {
    uint64_t rays_a = 0, rays_b = 0;
    const Rgb ta = a.ShadowTransmittance(s.p, s.dir, s.distance, MediumState(), &rays_a);
    const Rgb tb = b.ShadowTransmittance(s.p, s.dir, s.distance, MediumState(), &rays_b);
    // Segment lengths are summed in another order: equal to rounding, not bit for bit.
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(ta[c], tb[c], 1e-12 * tb[c] + 1e-300);
    std::vector<EmbreeScene::RawHit> hits(64);
    const int n = a.embree().IntersectAll(s.p, s.dir, 0.0, s.distance, hits.data(), 64);
    ASSERT_GE(n, 0);
    for (int k = 0; k < n; ++k) {
      if (a.embree().info(hits[k].geometry).kind == SurfaceKind::kGums) {
        ++through_gums;
        break;
      }
    }
  }
  EXPECT_GT(through_gums, 50) << "the segments must cross the gums mesh";
}

// The renderer's shadow transmittance equals the reference's (its own ray casting and priority
// rule) where gums and crown really overlap, from outside and from points inside the overlap.
TEST(RenderPriorityTest, ShadowTransmittanceThroughOverlapMatchesReference) {
  const TriangleMesh gums_mesh = GumsThroughCrown();
  Scene scene = ToothWithGums(&gums_mesh);
  scene.diffuse.clear();
  const VolumePathTracer tracer(scene);
  const ReferenceScene ref(scene);
  const int enamel = tracer.embree().enamel_geometry(0), gums = 2;
  int overlap = 0;
  int gums_to_enamel = 0, enamel_to_gums = 0;  // region changes the segments must include
  for (const Segment& s : SegmentsThroughTooth(200)) {
    uint64_t rays = 0;
    const Rgb t = tracer.ShadowTransmittance(s.p, s.dir, s.distance, MediumState(), &rays);
    const Rgb expected = ref.Transmittance(s.p, s.dir, s.distance, ref.EmptyState());
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(t[c], expected[c], 1e-9 * expected[c] + 1e-300);
    ReferenceScene::State state = ref.EmptyState();
    Eigen::Vector3d p = s.p;
    double left = s.distance;
    ReferenceScene::Hit h;
    for (int g = -1, tri = -1; ref.Nearest(p, s.dir, left, g, tri, &h);) {
      const int before = ref.Resolve(state);
      state[h.geometry] = s.dir.dot(h.normal) < 0;
      const int after = ref.Resolve(state);
      gums_to_enamel += before == gums && after == enamel;
      enamel_to_gums += before == enamel && after == gums;
      p += h.t * s.dir;
      left -= h.t;
      g = h.geometry;
      tri = h.triangle;
    }
  }
  EXPECT_GT(gums_to_enamel, 10);
  EXPECT_GT(enamel_to_gums, 10);
  // From points in the overlap (inside enamel and gums, outside dentin) towards every direction.
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d p(1.2 * std::sin(0.9 * i), 2.9 + 0.3 * std::sin(1.7 * i),
                            -0.7 + 0.5 * std::cos(1.1 * i));
    ASSERT_TRUE(IsInside(scene.teeth[0].enamel_mesh, p) && IsInside(gums_mesh, p) &&
                !IsInside(scene.teeth[0].dentin_mesh, p));
    const double z = 1 - (2 * i + 1.0) / 100, phi = 2.399963229728653 * i;
    const Eigen::Vector3d dir(std::sqrt(1 - z * z) * std::cos(phi),
                              std::sqrt(1 - z * z) * std::sin(phi), z);
    MediumState state;
    state.Set(enamel, true);
    state.Set(gums, true);
    ReferenceScene::State ref_state = ref.EmptyState();
    ref_state[enamel] = ref_state[gums] = 1;
    uint64_t rays = 0;
    const Rgb t = tracer.ShadowTransmittance(p, dir, 30, state, &rays);
    const Rgb expected = ref.Transmittance(p, dir, 30, ref_state);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(t[c], expected[c], 1e-9 * expected[c] + 1e-300);
    ++overlap;
    // Enamel priority, spelled out for the first segment: σt of enamel, not of the gums.
    ReferenceScene::Hit h;
    ASSERT_TRUE(ref.Nearest(p, dir, 30, -1, -1, &h));
    const Rgb first = tracer.ShadowTransmittance(p, dir, 0.999 * h.t, state, &rays);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(first[c], std::exp(-scene.teeth[0].enamel.sigma_t[c] * 0.999 * h.t), 1e-12);
    }
  }
  EXPECT_EQ(overlap, 100);
}

// A shadow ray with more crossings than one traversal gathers (the tracer's buffer holds 32)
// falls back to one nearest-hit query per crossing: ten teeth in a row give it 40 crossings, and
// its transmittance must still be the reference's, as it is for rays that fit the buffer.
TEST(RenderPriorityTest, ShadowTransmittanceBeyondOneTraversalsCrossingsMatchesReference) {
  Scene scene;
  for (int i = 0; i < 10; ++i) {
    Tooth t = MakeSphereTooth(2, 1, MakeMedium(Rgb(0.1, 0.2, 0.3), Rgb::Zero()),
                              MakeMedium(Rgb(0.25, 0.15, 0.1), Rgb::Zero()), 2);
    t.name = "t" + std::to_string(i);
    for (auto* mesh : {&t.enamel_mesh, &t.dentin_mesh}) {
      for (Eigen::Vector3d& p : mesh->positions) p.x() += 4.5 * i;
    }
    scene.teeth.push_back(t);
  }
  const VolumePathTracer tracer(scene);
  const ReferenceScene ref(scene);
  int overflowed = 0, fitted = 0;
  for (int i = 0; i < 40; ++i) {
    // Along the row, slightly off its axis, from before the first tooth to past the last; every
    // fourth ray stops inside the sixth tooth (fewer crossings: the gathered path).
    const Eigen::Vector3d p(-5, 0.3 * std::sin(1.3 * i), 0.3 * std::cos(0.7 * i));
    const Eigen::Vector3d dir = Eigen::Vector3d(1, 0.002 * std::sin(2.1 * i), 0).normalized();
    const double distance = i % 4 == 0 ? 26.0 : 50.0;
    std::vector<EmbreeScene::RawHit> hits(32);
    const int gathered = tracer.embree().IntersectAll(p, dir, 0.0, distance, hits.data(), 32);
    overflowed += gathered < 0;
    fitted += gathered >= 0;
    uint64_t rays = 0;
    const Rgb t = tracer.ShadowTransmittance(p, dir, distance, MediumState(), &rays);
    const Rgb expected = ref.Transmittance(p, dir, distance, ref.EmptyState());
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(t[c], expected[c], 1e-9 * expected[c] + 1e-300) << "ray " << i;
      EXPECT_LT(expected[c], 0.5) << "ray " << i << ": it must cross the teeth";
    }
    // The fallback costs a query per crossing: one traversal, then 41 nearest-hit queries.
    if (gathered < 0) {
      EXPECT_GT(rays, 32u) << "ray " << i;
    }
  }
  EXPECT_EQ(overflowed, 30);
  EXPECT_EQ(fitted, 10);
}

// ---- (c) Rendered: absorbing tooth and gums before a backdrop, max_depth = 1, against the
// reference's exact Fresnel branch sum (as in render_analytic_test).
ReferenceComparison RenderAgainstReference(const Scene& scene, const Scene& reference_scene,
                                           uint64_t first_seed) {
  std::string error;
  auto renderer = Renderer::Create(scene, &error);
  EXPECT_TRUE(renderer) << error;
  if (!renderer) return {};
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
      kRenders, first_seed);
  const ReferenceScene ref(reference_scene);
  const PointLight& light = reference_scene.lights[0];
  const PixelReference reference = ComputePixelReference(
      reference_scene.cameras[0], 32,
      [&](const Eigen::Vector3d& o, const Eigen::Vector3d& d, bool, Rgb* neglected) {
        return ref.ExpectedFirstDiffuseRadiance(o, d, light, neglected);
      });
  return CompareToReference(stats, reference);
}

void ExpectAgreement(const char* name, const ReferenceComparison& r) {
  std::printf(
      "%s: %d cells with SE > 0, max |z| %.2f, mean z^2 %.3f, global z (%.2f, %.2f, %.2f), "
      "max bound/SE %.3f\n",
      name, r.cells, r.max_abs_z, r.mean_z2, r.global_z[0], r.global_z[1], r.global_z[2],
      r.max_bound_over_se);
  EXPECT_EQ(r.failed_cells, 0) << r.failures;
  EXPECT_TRUE(r.global_ok) << "global z " << r.global_z.transpose();
  EXPECT_LT(r.mean_z2, 2.0);
  EXPECT_GT(r.cells, 100);
}

// Gums entirely inside the enamel are invisible: the image is (statistically) that of the tooth
// alone, whose reference is computed without any gums.
TEST(RenderPriorityTest, GumsInsideEnamelRenderAsToothAlone) {
  const TriangleMesh gums_mesh = GumsInsideEnamel();
  const Scene with = ToothWithGums(&gums_mesh);
  const Scene without = ToothWithGums(nullptr);
  ExpectAgreement("gums inside enamel", RenderAgainstReference(with, without, 3001));
}

// A crown dipping into a strongly absorbing (red) gums block: where the camera ray is inside
// both, it sees enamel. A wrong priority would darken green and blue there by orders of
// magnitude.
TEST(RenderPriorityTest, CrownInsideGumsRendersAsTooth) {
  const TriangleMesh gums_mesh = GumsThroughCrown();
  const Scene scene = ToothWithGums(&gums_mesh);
  // The camera must see pixels whose ray runs inside enamel and gums at once.
  const ReferenceScene ref(scene);
  const Camera& camera = scene.cameras[0];
  const Eigen::Vector3d eye = testing::ReferenceCameraCenter(camera);
  int overlap_pixels = 0;
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector3d d = testing::ReferenceCameraRay(camera, x + 0.5, y + 0.5);
      ReferenceScene::State state = ref.EmptyState();
      Eigen::Vector3d p = eye;
      int skip_g = -1, skip_t = -1;
      bool both = false;
      ReferenceScene::Hit h;
      while (ref.Nearest(p, d, 1e9, skip_g, skip_t, &h) &&
             ref.kind(h.geometry) != testing::ReferenceKind::kDiffuse) {
        state[h.geometry] = d.dot(h.normal) < 0;
        both |= state[0] && state[2];
        p += h.t * d;
        skip_g = h.geometry;
        skip_t = h.triangle;
      }
      overlap_pixels += both;
    }
  }
  EXPECT_GE(overlap_pixels, 6);
  ExpectAgreement("crown inside gums", RenderAgainstReference(scene, scene, 4001));
}

}  // namespace
}  // namespace ivory
