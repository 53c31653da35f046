// Whole-image properties of the renderer on small analytic scenes.
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace ivory
