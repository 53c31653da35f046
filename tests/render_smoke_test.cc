// Whole-image properties of the renderer on small analytic scenes.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <thread>

#include "render/renderer.h"
#include "tests/test_scenes.h"

namespace ivory {
namespace {

using testing::LookAtCamera;
using testing::MakeMedium;
using testing::MakeSphereTooth;

Scene SphereToothScene() {
  Scene scene;
  scene.render.spp = 4;
  scene.cameras.push_back(LookAtCamera("c", {0, 0, 60}, 24, 16, 120));
  PointLight light;
  light.name = "L";
  light.position = {20, -30, 80};
  light.intensity = Rgb::Constant(1e4);
  scene.lights.push_back(light);
  scene.teeth.push_back(MakeSphereTooth(4, 2, MakeMedium(Rgb(1.0, 1.2, 1.5), Rgb(0.99, 0.98, 0.97)),
                                        MakeMedium(Rgb(3, 3.5, 4), Rgb(0.95, 0.9, 0.8))));
  return scene;
}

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
// thread, so "--threads=2" ran on one core and the test above compared one thread with one.
TEST(RenderSmokeTest, TwoThreadRenderRunsOnTwoThreads) {
  if (std::thread::hardware_concurrency() < 2) GTEST_SKIP() << "one core: nothing to check";
  Scene scene = SphereToothScene();
  scene.cameras[0] = LookAtCamera("c", {0, 0, 60}, 64, 64, 120);  // 16 tiles of 16 x 16
  std::string error;
  auto renderer = Renderer::Create(scene, &error);
  ASSERT_TRUE(renderer) << error;
  RenderOptions options;
  options.threads = 2;
  options.spp = 32;
  // On a loaded machine (CTest runs tests side by side) the worker may get no CPU before one
  // render is done; under the cap no render ever uses two. So render until two threads have
  // traced tiles, for up to 20 s.
  int most = 0;
  const auto start = std::chrono::steady_clock::now();
  while (most < 2 && std::chrono::steady_clock::now() - start < std::chrono::seconds(20)) {
    RenderStats stats;
    renderer->Render(0, 0, options, &stats);
    most = std::max(most, stats.threads_used);
  }
  EXPECT_EQ(most, 2) << "a 2-thread render ran its tiles on " << most << " thread(s)";
  options.threads = 1;
  RenderStats one;
  renderer->Render(0, 0, options, &one);
  EXPECT_EQ(one.threads_used, 1);
}

}  // namespace
}  // namespace ivory
