// Whole-image properties of the renderer on small analytic scenes.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <set>
#include <thread>

#include "render/renderer.h"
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

}  // namespace
}  // namespace ivory
