// Whole-image properties of the renderer on small analytic scenes.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <set>
#include <thread>

#include "data/scene_parameters.h"
#include "render/renderer.h"
#include "render/volume_path_tracer.h"
#include "tests/test_scenes.h"

namespace ivory {
namespace {

using testing::LookAtCamera;

Scene SphereToothScene() { return testing::LitSphereToothScene(); }

TEST(RenderSmokeTest, SameImageForOneAndTwoThreadsDifferentForAnotherSeed) {
  const Scene scene = SphereToothScene();
  std::string error;
  auto renderer = Renderer::Create(scene, &error);
  ASSERT_TRUE(renderer) << error;
  RenderOptions options;
  options.threads = 1;
  const Image a = renderer->Render(0, 0, options);
  options.threads = 2;
  const Image b = renderer->Render(0, 0, options);
  EXPECT_EQ(a.pixels, b.pixels);
  options.seed = 7;
  const Image c = renderer->Render(0, 0, options);
  EXPECT_NE(a.pixels, c.pixels);
  double sum = 0;
  for (float v : a.pixels) sum += v;
  EXPECT_GT(sum, 0) << "a lit translucent sphere must be visible";
}

// Issue 12: an Embree device created with "threads=1" capped the whole process's TBB at one
// thread (a tbb::global_control), so "--threads=2" ran on one core and the test above compared
// one thread with one. Two checks: no cap is active once a renderer exists, and a 2-thread render
// really runs tiles on two threads. For the second, the first thread to begin a tile waits (up to
// 60 s, asleep) until another thread has begun one: under the cap none ever does; without it the
// worker gets the CPU the sleeping thread leaves, however loaded the machine (CTest runs tests
// side by side, and a free-running render was once done before the worker was scheduled).
TEST(RenderSmokeTest, TwoThreadRenderRunsOnTwoThreads) {
  if (std::thread::hardware_concurrency() < 2) GTEST_SKIP() << "one core: nothing to check";
  Scene scene = SphereToothScene();
  scene.cameras[0] = LookAtCamera("c", {0, 0, 60}, 64, 64, 120);  // 16 tiles of 16 x 16
  std::string error;
  auto renderer = Renderer::Create(scene, &error);
  ASSERT_TRUE(renderer) << error;
  EXPECT_GE(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism), 2u)
      << "a process-wide TBB thread cap is active";

  std::mutex mutex;
  std::condition_variable second_thread;
  std::set<std::thread::id> began;
  bool waited = false;  // only the first tile waits
  RenderOptions options;
  options.threads = 2;
  options.spp = 2;
  options.tile_begins = [&](int) {
    std::unique_lock<std::mutex> lock(mutex);
    began.insert(std::this_thread::get_id());
    if (began.size() >= 2) {
      second_thread.notify_all();
      return;
    }
    if (waited) return;
    waited = true;
    second_thread.wait_for(lock, std::chrono::seconds(60), [&] { return began.size() >= 2; });
  };
  RenderStats stats;
  renderer->Render(0, 0, options, &stats);
  EXPECT_EQ(stats.threads_used, 2)
      << "a 2-thread render ran its tiles on " << stats.threads_used << " thread(s)";
  options.threads = 1;
  options.tile_begins = nullptr;
  RenderStats one;
  renderer->Render(0, 0, options, &one);
  EXPECT_EQ(one.threads_used, 1);
}

// A pass limited to some tiles (the distributed solve's chunks of a large photo) traces exactly
// those pixels, each as the whole-image pass does: the parts' images put together are the whole
// image bit for bit, and a part's gradient is the whole pass's gradient with the adjoint zero
// outside the part, bit for bit, tile by tile.
TEST(RenderSmokeTest, SomeTilesTraceTheirPixelsAsTheWholeImageDoes) {
  Scene scene = SphereToothScene();
  scene.cameras[0] = LookAtCamera("c", {0, 0, 60}, 40, 36, 120);  // 3 x 3 tiles, partial edges
  ASSERT_EQ(RenderTileCount(40, 36), 9);
  EXPECT_EQ(RenderTileOf(39, 35, 40), 8);
  EXPECT_EQ(RenderTileOf(16, 0, 40), 1);
  EXPECT_EQ(RenderTileOf(0, 16, 40), 3);
  const VolumePathTracer tracer(scene);
  const ParameterLayout layout = LayoutOf(scene);
  RenderOptions options;
  options.threads = 2;
  const std::vector<Rgb> whole = tracer.RenderRadiance(0, 0, options);
  std::vector<Rgb> adjoint(whole.size());
  for (size_t p = 0; p < whole.size(); ++p) adjoint[p] = whole[p] - Rgb::Constant(0.05);
  std::vector<double> whole_gradient(layout.size(), 0.0);
  tracer.RenderGradient(0, 0, adjoint, layout, options, GradientPassOptions(), &whole_gradient);
  std::vector<Rgb> joined(whole.size(), Rgb::Zero());
  std::vector<double> summed(layout.size(), 0.0);
  int tiles_with_gradient = 0;  // those that see the tooth
  constexpr int kParts = 4;  // tile t in part t mod 4: parts of 3, 2, 2 and 2 of the 9 tiles
  for (int offset = 0; offset < kParts; ++offset) {
    std::vector<char> traced(9, 0);
    for (int t = offset; t < 9; t += kParts) traced[t] = 1;
    options.traced_tiles = &traced;
    RenderStats stats;
    const std::vector<Rgb> part = tracer.RenderRadiance(0, 0, options, &stats);
    uint64_t pixels = 0;
    std::vector<Rgb> masked(adjoint.size(), Rgb::Zero());
    for (int y = 0; y < 36; ++y) {
      for (int x = 0; x < 40; ++x) {
        const size_t p = size_t(y) * 40 + x;
        const int tile = RenderTileOf(x, y, 40);
        if (tile % kParts == offset) {
          ++pixels;
          EXPECT_TRUE((part[p] == whole[p]).all()) << "pixel " << x << ", " << y;
          joined[p] = part[p];
          masked[p] = adjoint[p];
        } else {
          EXPECT_TRUE((part[p] == 0).all()) << "pixel " << x << ", " << y << " not traced";
        }
      }
    }
    EXPECT_EQ(stats.paths, pixels * scene.render.spp);
    std::vector<double> chunk(layout.size(), 0.0), reference(layout.size(), 0.0);
    tracer.RenderGradient(0, 0, adjoint, layout, options, GradientPassOptions(), &chunk);
    RenderOptions all = options;
    all.traced_tiles = nullptr;
    tracer.RenderGradient(0, 0, masked, layout, all, GradientPassOptions(), &reference);
    EXPECT_EQ(chunk, reference) << "tiles " << offset << " mod " << kParts;
    VolumePathTracer::TileGradients by_tile, by_tile_all;
    tracer.RenderGradientByTile(0, 0, adjoint, layout, options, GradientPassOptions(), &by_tile);
    tracer.RenderGradientByTile(0, 0, adjoint, layout, all, GradientPassOptions(), &by_tile_all);
    ASSERT_EQ(by_tile.size(), 9u);
    for (int t = 0; t < 9; ++t) {
      if (t % kParts == offset) {
        EXPECT_EQ(by_tile[t], by_tile_all[t]) << "tile " << t;
        tiles_with_gradient += !by_tile[t].empty();
      } else {
        EXPECT_TRUE(by_tile[t].empty()) << "tile " << t << " not traced";
      }
    }
    for (int i = 0; i < layout.size(); ++i) summed[i] += chunk[i];
  }
  EXPECT_GE(tiles_with_gradient, 4);
  for (size_t p = 0; p < whole.size(); ++p) EXPECT_TRUE((joined[p] == whole[p]).all()) << p;
  double norm = 0;
  for (double g : whole_gradient) norm = std::max(norm, std::abs(g));
  ASSERT_GT(norm, 0);
  for (int i = 0; i < layout.size(); ++i) {
    EXPECT_NEAR(summed[i], whole_gradient[i], 1e-12 * norm) << layout.name(i);
  }
}

// Enamel and dentin with the same albedo and phase make the blend inert: the image pass skips
// the closest-point query. Its image and the gradient pass's split of ∂/∂α and ∂/∂(β, g) between
// the two media must be those of a blend that is not quite inert (the dentin albedo 1e-9 lower),
// which takes every query: the same random numbers, so the same paths.
TEST(RenderSmokeTest, AnInertBlendRendersAndDifferentiatesAsANearlyInertOne) {
  Scene inert = SphereToothScene();
  inert.cameras[0] = LookAtCamera("c", {0, 0, 60}, 24, 24, 120);
  Tooth& tooth = inert.teeth[0];
  tooth.dentin.albedo = tooth.enamel.albedo;
  tooth.dentin.phase = tooth.enamel.phase;
  tooth.dentin_modes = testing::StretchModes(tooth.dentin_mesh, 0.3);
  ASSERT_TRUE(BlendIsInert(inert.teeth[0]));
  Scene nearly = inert;
  nearly.teeth[0].dentin.albedo *= 1 - 1e-9;
  ASSERT_FALSE(BlendIsInert(nearly.teeth[0]));

  const VolumePathTracer a(inert), b(nearly);
  const ParameterLayout layout = LayoutOf(inert);
  RenderOptions options;
  options.threads = 2;
  const std::vector<Rgb> image_a = a.RenderRadiance(0, 0, options);
  const std::vector<Rgb> image_b = b.RenderRadiance(0, 0, options);
  double peak = 0;
  for (const Rgb& c : image_a) peak = std::max(peak, c.maxCoeff());
  ASSERT_GT(peak, 0);
  for (size_t p = 0; p < image_a.size(); ++p) {
    EXPECT_LT((image_a[p] - image_b[p]).abs().maxCoeff(), 1e-7 * peak) << "pixel " << p;
  }

  std::vector<Rgb> adjoint(image_a.size());
  for (size_t p = 0; p < adjoint.size(); ++p) adjoint[p] = image_a[p] - Rgb::Constant(0.05);
  std::vector<double> grad_a(layout.size(), 0.0), grad_b(layout.size(), 0.0);
  a.RenderGradient(0, 0, adjoint, layout, options, GradientPassOptions(), &grad_a);
  b.RenderGradient(0, 0, adjoint, layout, options, GradientPassOptions(), &grad_b);
  double norm = 0;
  for (double g : grad_b) norm = std::max(norm, std::abs(g));
  ASSERT_GT(norm, 0);
  for (const bool dentin : {false, true}) {
    for (const MediumParameter m : {MediumParameter::kAlbedo, MediumParameter::kG1}) {
      const int i = layout.ToothMedium(0, dentin, m);
      EXPECT_GT(std::abs(grad_b[i]), 1e-3 * norm) << layout.name(i) << " must be seen";
    }
  }
  for (int i = 0; i < layout.size(); ++i) {
    EXPECT_NEAR(grad_a[i], grad_b[i], 1e-6 * norm) << layout.name(i);
  }
}

// bench/render_bench's BM_ReplayedRays replays a pass's ray log with IntersectUnrefined and
// IntersectAll: the log must hold exactly the Embree queries that RenderStats::rays counts (the
// ratio to Embree's rate divides by that count), of both kinds, and Intersect must be its
// unrefined traversal refined, bit for bit.
TEST(RenderSmokeTest, RayLogHoldsTheQueriesThatRenderStatsCounts) {
  const Scene scene = SphereToothScene();
  VolumePathTracer tracer(scene);
  EmbreeScene::RayLog log;
  tracer.mutable_embree()->set_ray_log(&log);
  RenderOptions options;
  options.threads = 2;
  options.spp = 2;
  RenderStats stats;
  tracer.RenderRadiance(0, 0, options, &stats);
  tracer.mutable_embree()->set_ray_log(nullptr);
  ASSERT_GT(stats.rays, 0u);
  EXPECT_EQ(log.rays.size(), stats.rays);
  int nearest = 0, gathering = 0;
  for (const EmbreeScene::LoggedRay& r : log.rays) (r.capacity == 0 ? nearest : gathering)++;
  EXPECT_GT(nearest, 0);
  EXPECT_GT(gathering, 0);
  int compared = 0;
  for (const EmbreeScene::LoggedRay& r : log.rays) {
    if (r.capacity != 0 || compared == 500) continue;
    SurfaceHit hit, refined;
    EmbreeScene::RawHit raw;
    const bool found = tracer.embree().Intersect(r.origin, r.dir, r.t_min, r.t_max, &hit);
    ASSERT_EQ(tracer.embree().IntersectUnrefined(r.origin, r.dir, r.t_min, r.t_max, &raw), found);
    if (!found) continue;
    ++compared;
    tracer.embree().RefineHit(r.origin, r.dir, raw, &refined);
    EXPECT_EQ(refined.t, hit.t);
    EXPECT_EQ(refined.triangle, hit.triangle);
    EXPECT_EQ(refined.geometry, hit.geometry);
  }
  EXPECT_GT(compared, 0);
  const size_t logged = log.rays.size();
  tracer.RenderRadiance(0, 0, options, &stats);  // no log set: nothing is added
  EXPECT_EQ(log.rays.size(), logged);
}

}  // namespace
}  // namespace ivory
