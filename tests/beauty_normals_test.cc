// The beauty pass's smooth shading normals (issue 19): its highlight follows the surface the
// mesh approximates, not the mesh's facets, while the image and gradient passes, which the fit
// differentiates, never see them.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "data/scene_parameters.h"
#include "model/constants.h"
#include "render/pinhole_camera.h"
#include "render/volume_path_tracer.h"
#include "tests/test_scenes.h"

namespace ivory {
namespace {

using testing::LookAtCamera;
using testing::MakeBox;
using testing::MakeMedium;
using testing::MakeSphereTooth;

Scene TranslucentSphereScene() {
  Scene scene = testing::LitSphereToothScene(/*subdivisions=*/2);
  DiffuseObject backdrop;
  backdrop.name = "backdrop";
  backdrop.mesh = MakeBox({-60, -60, -30}, {60, 60, -20});
  scene.diffuse.push_back(backdrop);
  return scene;
}

// The scene's hits carry barycentrics in the order of their triangle's vertices, so that the
// enamel's shading normal at a hit on a coarse sphere is the sphere's normal there (to the
// ~0.6° of the vertex normals themselves), where the facet's normal is off by up to ~10°. The
// dentin and the backdrop get no vertex normals: their shading normal is the geometric one.
TEST(BeautyNormalsTest, ShadingNormalAtHitsFollowsTheSphere) {
  const Scene scene = TranslucentSphereScene();
  const EmbreeScene embree(scene);
  const int enamel = embree.enamel_geometry(0);
  EXPECT_EQ(embree.vertex_normals(enamel).size(), scene.teeth[0].enamel_mesh.positions.size());
  EXPECT_TRUE(embree.vertex_normals(embree.dentin_geometry(0)).empty());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-3.9, 3.9);
  double worst_shading = 0, worst_facet = 0;
  int hits = 0;
  for (int i = 0; i < 400; ++i) {
    const Eigen::Vector3d origin(u(rng), u(rng), 30);
    SurfaceHit hit;
    if (!embree.Intersect(origin, Eigen::Vector3d(0, 0, -1), 0, 1e30, &hit)) continue;
    if (hit.geometry != enamel) continue;
    ++hits;
    const Eigen::Vector3d sphere = hit.position.normalized();
    auto degrees = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      return std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / kPi;
    };
    worst_shading = std::max(worst_shading, degrees(embree.ShadingNormal(hit), sphere));
    worst_facet = std::max(worst_facet, degrees(hit.normal, sphere));
  }
  std::printf("%d hits: worst angle to the sphere's normal %.3f° shading, %.3f° facet\n", hits,
              worst_shading, worst_facet);
  EXPECT_GT(hits, 200);
  EXPECT_LT(worst_shading, 1.0);
  EXPECT_GT(worst_facet, 5.0);
  // A hit on the backdrop: no vertex normals, the geometric normal.
  SurfaceHit back;
  ASSERT_TRUE(embree.Intersect({10, 10, 30}, Eigen::Vector3d(0, 0, -1), 0, 1e30, &back));
  EXPECT_EQ(embree.info(back.geometry).kind, SurfaceKind::kDiffuse);
  EXPECT_EQ(embree.ShadingNormal(back), back.normal);
}

struct Passes {
  std::vector<Rgb> image, beauty;
  std::vector<double> gradient;
};

Passes RenderPasses(const VolumePathTracer& tracer) {
  RenderOptions options;
  options.threads = 2;
  Passes passes;
  passes.image = tracer.RenderRadiance(0, 0, options);
  const ParameterLayout layout = LayoutOf(tracer.scene());
  const std::vector<Rgb> adjoint(passes.image.size(), Rgb::Ones());
  passes.gradient.assign(layout.size(), 0.0);
  tracer.RenderGradient(0, 0, adjoint, layout, options, GradientPassOptions(), &passes.gradient);
  options.beauty = true;
  passes.beauty = tracer.RenderRadiance(0, 0, options);
  return passes;
}

bool BitIdentical(const std::vector<Rgb>& a, const std::vector<Rgb>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if ((a[i] != b[i]).any()) return false;
  }
  return true;
}

// Tilting every enamel vertex normal by up to ~35° changes the beauty render and leaves the
// image and gradient passes bit for bit as they were: those passes never read shading normals.
TEST(BeautyNormalsTest, ImageAndGradientPassesIgnoreVertexNormals) {
  const Scene scene = TranslucentSphereScene();
  VolumePathTracer tracer(scene);
  const Passes before = RenderPasses(tracer);
  const int enamel = tracer.embree().enamel_geometry(0);
  std::vector<Eigen::Vector3d> tilted = tracer.embree().vertex_normals(enamel);
  ASSERT_EQ(tilted.size(), scene.teeth[0].enamel_mesh.positions.size());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.35, 0.35);
  for (Eigen::Vector3d& n : tilted) n = (n + Eigen::Vector3d(u(rng), u(rng), u(rng))).normalized();
  tracer.mutable_embree()->SetVertexNormals(enamel, tilted);
  const Passes after = RenderPasses(tracer);

  EXPECT_TRUE(BitIdentical(before.image, after.image));
  EXPECT_EQ(before.gradient, after.gradient);
  EXPECT_FALSE(BitIdentical(before.beauty, after.beauty));
  double image_sum = 0, gradient_norm = 0;
  for (const Rgb& p : before.image) image_sum += p.sum();
  for (double g : before.gradient) gradient_norm += g * g;
  EXPECT_GT(image_sum, 0);
  EXPECT_GT(gradient_norm, 0);
}

// A black, opaque-looking sphere (albedo 0, σt 20/mm: nothing comes back from inside) shows
// only its highlight. Tessellated coarsely (320 triangles, a facet ~7 pixels across) and finely
// (20,480), the beauty renders agree with smooth normals; with the facets' normals the coarse
// highlight is a few flat-lit facets, far from the fine one (measured: relative L1 difference
// 0.058 against 0.64).
Scene BlackSphereScene(int subdivisions) {
  Scene scene;
  scene.render.spp = 16;
  scene.cameras.push_back(LookAtCamera("c", {0, 0, 40}, 64, 64, 240));
  PointLight light;
  light.name = "L";
  light.position = {25, -15, 40};
  light.intensity = Rgb::Constant(1e4);
  scene.lights.push_back(light);
  const Medium black = MakeMedium(Rgb::Constant(20), Rgb::Zero());
  scene.teeth.push_back(MakeSphereTooth(4, 2, black, black, subdivisions));
  scene.teeth[0].surface.eta = 1.631;
  return scene;
}

struct Highlight {
  double sum = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  int bright_pixels = 0;  // above half the peak
};

Highlight MeasureHighlight(const std::vector<Rgb>& image, int width) {
  Highlight h;
  double peak = 0;
  for (size_t i = 0; i < image.size(); ++i) {
    const double v = image[i].mean();
    h.sum += v;
    h.centroid += v * Eigen::Vector2d(double(i % width), double(i / width));
    peak = std::max(peak, v);
  }
  h.centroid /= h.sum;
  for (const Rgb& p : image) h.bright_pixels += p.mean() > 0.5 * peak;
  return h;
}

double RelativeL1(const std::vector<Rgb>& a, const std::vector<Rgb>& b) {
  double diff = 0, total = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    diff += (a[i] - b[i]).abs().sum();
    total += b[i].sum();
  }
  return diff / total;
}

TEST(BeautyNormalsTest, CoarseSphereHighlightMatchesFineSphere) {
  const Scene coarse_scene = BlackSphereScene(2), fine_scene = BlackSphereScene(5);
  VolumePathTracer coarse(coarse_scene), fine(fine_scene);
  RenderOptions options;
  options.beauty = true;
  options.threads = 2;
  const std::vector<Rgb> fine_image = fine.RenderRadiance(0, 0, options);
  const std::vector<Rgb> smooth = coarse.RenderRadiance(0, 0, options);
  options.beauty_smooth_normals = false;
  const std::vector<Rgb> faceted = coarse.RenderRadiance(0, 0, options);

  const Highlight f = MeasureHighlight(fine_image, 64), s = MeasureHighlight(smooth, 64),
                  c = MeasureHighlight(faceted, 64);
  const double smooth_l1 = RelativeL1(smooth, fine_image),
               faceted_l1 = RelativeL1(faceted, fine_image);
  std::printf(
      "fine: sum %.4g, centroid (%.2f, %.2f), %d bright px\n"
      "coarse smooth: sum %.4g, centroid (%.2f, %.2f), %d bright px, L1 to fine %.3f\n"
      "coarse faceted: sum %.4g, centroid (%.2f, %.2f), %d bright px, L1 to fine %.3f\n",
      f.sum, f.centroid.x(), f.centroid.y(), f.bright_pixels, s.sum, s.centroid.x(), s.centroid.y(),
      s.bright_pixels, smooth_l1, c.sum, c.centroid.x(), c.centroid.y(), c.bright_pixels,
      faceted_l1);
  EXPECT_GT(f.sum, 0);
  EXPECT_NEAR(s.sum, f.sum, 0.05 * f.sum);
  EXPECT_LT((s.centroid - f.centroid).norm(), 0.5);
  EXPECT_LT(smooth_l1, 0.2);
  EXPECT_GT(faceted_l1, 3 * smooth_l1);
  // The highlight's core, not a flat-lit block of facets (measured: 13, 13 and 144 pixels).
  EXPECT_LE(std::abs(s.bright_pixels - f.bright_pixels), 0.3 * f.bright_pixels + 2);
  EXPECT_GT(c.bright_pixels, 3 * f.bright_pixels);
}

// Where the shading normal disagrees with the facet, the facet decides the side: the black
// coarse sphere lit from the side (+x, 90° from the camera) has facets just past the terminator
// that face away from the light while their interpolated normals still lean towards it. Their
// pixels must stay exactly black (the light connection would pass through the facet, and the
// shadow ray through the thin cap beyond it is far from opaque), while the lit side is bright.
TEST(BeautyNormalsTest, FacetsFacingAwayFromTheLightGetNoHighlight) {
  Scene scene = BlackSphereScene(2);
  scene.lights[0].position = {200, 0, 0};
  VolumePathTracer tracer(scene);
  RenderOptions options;
  options.beauty = true;
  options.beauty_roughness = 0.5;  // a broad lobe: the terminator gets light if anything leaks
  options.threads = 2;
  const std::vector<Rgb> image = tracer.RenderRadiance(0, 0, options);
  const Camera& camera = scene.cameras[0];
  const PinholeCamera pinhole(camera);
  const EmbreeScene& embree = tracer.embree();
  double away_sum = 0, lit_sum = 0;
  int away = 0, away_leaning = 0;
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      // The pixel is "away" when its centre and corners all see facets facing away from the light
      // (the box filter integrates over the whole pixel).
      bool all_away = true, any_leaning = false;
      for (const auto& [dx, dy] : {std::pair(0.5, 0.5), std::pair(0.0, 0.0), std::pair(1.0, 0.0),
                                   std::pair(0.0, 1.0), std::pair(1.0, 1.0)}) {
        SurfaceHit hit;
        if (!embree.Intersect(pinhole.center(), pinhole.Direction(x + dx, y + dy), 0, 1e30, &hit)) {
          all_away = false;
          break;
        }
        const Eigen::Vector3d wl = (scene.lights[0].position - hit.position).normalized();
        all_away = all_away && hit.normal.dot(wl) < 0;
        any_leaning = any_leaning || embree.ShadingNormal(hit).dot(wl) > 0;
      }
      const double v = image[size_t(y) * camera.width + x].sum();
      if (all_away) {
        ++away;
        away_leaning += any_leaning;
        away_sum += v;
      } else {
        lit_sum += v;
      }
    }
  }
  std::printf("%d pixels on facets facing away (%d with shading normals towards the light)\n", away,
              away_leaning);
  EXPECT_GT(away_leaning, 10);
  EXPECT_EQ(away_sum, 0.0);
  EXPECT_GT(lit_sum, 0.0);
}

}  // namespace
}  // namespace ivory
