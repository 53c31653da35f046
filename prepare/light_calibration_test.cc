// Light intensities recovered from ivory's own renders of a Lambertian reference (a sphere and a
// plane, scene `diffuse` entries of known albedo) within 1 %, and the light CSV's errors.
#include "prepare/light_calibration.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "render/renderer.h"
#include "tests/test_scenes.h"
#include "tests/test_util.h"

namespace ivory {
namespace {

using testing::LookAtCamera;

struct Case {
  Scene scene;
  ReferenceGeometry reference;
  Rgb albedo;
};

Case SphereCase() {
  Case c;
  c.albedo = Rgb(0.62, 0.48, 0.35);
  DiffuseObject sphere;
  sphere.name = "spectralon";
  // 20,480 facets: the mesh's flat facets depart from the sphere by < 2e-4 of the radius.
  sphere.mesh = testing::MakeSphere(Eigen::Vector3d(3, -2, 0), 12, 5);
  sphere.albedo = c.albedo;
  c.scene.diffuse.push_back(sphere);
  c.scene.cameras.push_back(LookAtCamera("c", {0, 0, 90}, 40, 40, 130));
  c.reference.kind = ReferenceGeometry::kSphere;
  c.reference.center = Eigen::Vector3d(3, -2, 0);
  c.reference.radius = 12;
  return c;
}

Case PlaneCase() {
  Case c;
  c.albedo = Rgb(0.9, 0.9, 0.88);
  DiffuseObject card;
  card.name = "card";
  card.mesh = testing::MakeBox({-40, -40, -4}, {40, 40, 0});  // its front face: z = 0
  card.albedo = c.albedo;
  c.scene.diffuse.push_back(card);
  // The estimate's plane is unbounded: the view stays inside the card (a real card needs
  // --reference_mask).
  c.scene.cameras.push_back(LookAtCamera("c", {10, 5, 150}, 32, 24, 90));
  c.reference.kind = ReferenceGeometry::kPlane;
  c.reference.point = Eigen::Vector3d(0, 0, 0);
  c.reference.normal = Eigen::Vector3d(0, 0, 1);
  return c;
}

void ExpectRecovered(Case c, const std::vector<Eigen::Vector3d>& positions,
                     const std::vector<Rgb>& intensities) {
  for (size_t i = 0; i < positions.size(); ++i) {
    PointLight light;
    light.name = "L" + std::to_string(i);
    light.position = positions[i];
    light.intensity = intensities[i];
    c.scene.lights.push_back(light);
  }
  c.scene.render.spp = 16;
  std::string error;
  auto renderer = Renderer::Create(c.scene, &error);
  ASSERT_TRUE(renderer) << error;
  for (size_t i = 0; i < positions.size(); ++i) {
    RenderOptions options;
    options.seed = 11 + i;
    const Image photo = renderer->Render(0, static_cast<int>(i), options);
    LightEstimate e;
    ASSERT_TRUE(EstimateLightIntensity(c.scene.cameras[0], c.reference, c.albedo, positions[i],
                                       photo, nullptr, {}, &e, &error))
        << error;
    const Rgb relative = e.intensity / intensities[i] - 1;
    std::printf("light %zu: %d pixels, relative error %+.5f %+.5f %+.5f, RMS residual %.4f\n", i,
                e.pixels, relative[0], relative[1], relative[2], e.relative_rms);
    EXPECT_GT(e.pixels, 100);
    EXPECT_LT(relative.abs().maxCoeff(), 0.01) << i;
    // The estimate depends on the albedo as 1/albedo: a wrong one is caught, not absorbed.
    LightEstimate wrong;
    ASSERT_TRUE(EstimateLightIntensity(c.scene.cameras[0], c.reference, c.albedo * 1.05,
                                       positions[i], photo, nullptr, {}, &wrong, &error));
    EXPECT_NEAR((wrong.intensity * 1.05 / e.intensity - 1).abs().maxCoeff(), 0, 1e-9);
  }
}

TEST(LightCalibrationTest, RecoversIntensitiesFromARenderedLambertianSphere) {
  ExpectRecovered(SphereCase(), {{60, 80, 200}, {-150, -20, 120}},
                  {Rgb(4e4, 5.5e4, 3e4), Rgb(9e4, 7e4, 8e4)});
}

TEST(LightCalibrationTest, RecoversIntensitiesFromARenderedLambertianPlane) {
  ExpectRecovered(PlaneCase(), {{0, 100, 300}, {-200, 0, 150}},
                  {Rgb(1.5e5, 1.2e5, 1e5), Rgb(5e4, 6e4, 7e4)});
}

// The photo must be at the camera's size; the reference must be seen lit.
TEST(LightCalibrationTest, RefusesAPhotoOfAnotherSizeAndAnUnseenReference) {
  const Case c = SphereCase();
  LightEstimate e;
  std::string error;
  EXPECT_FALSE(EstimateLightIntensity(c.scene.cameras[0], c.reference, c.albedo, {0, 0, 100},
                                      Image(20, 40, 3), nullptr, {}, &e, &error));
  EXPECT_NE(error.find("20x40"), std::string::npos) << error;
  ReferenceGeometry behind = c.reference;
  behind.center = Eigen::Vector3d(0, 0, 200);  // behind the camera
  EXPECT_FALSE(EstimateLightIntensity(c.scene.cameras[0], behind, c.albedo, {0, 0, 100},
                                      Image(40, 40, 3), nullptr, {}, &e, &error));
  EXPECT_NE(error.find("no pixel"), std::string::npos) << error;
}

TEST(LightCsvTest, ReadsRowsAndNamesTheMissingValue) {
  TempDir dir("lights");
  std::ofstream(dir / "lights.csv") << "name,x,y,z,photo\nL00,1,2,3,ref/L00.exr\n\n"
                                       "# the second light\nL01,-1,0.5,1e3,/abs/L01.exr\n";
  std::vector<LightRow> rows;
  std::string error;
  ASSERT_TRUE(ReadLightCsv(dir / "lights.csv", &rows, &error)) << error;
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].photo, dir / "ref/L00.exr");
  EXPECT_EQ(rows[1].photo, "/abs/L01.exr");
  EXPECT_DOUBLE_EQ(rows[1].position.z(), 1000);
  struct Bad {
    std::string text, message;
  } bad[] = {
      {"L00,1,,3,a.exr\n", "line 1: y is missing"},
      {"L00,1,2,3\n", "line 1: 4 fields"},
      {"name,x,y,z,photo\nL00,1,2,three,a.exr\n", "line 2: z = \"three\" is not a number"},
      {"L00,1,2,3,a.exr\nL00,1,2,3,b.exr\n", "repeats line 1"},
      {"name,x,y,z,photo\n", "no light rows"},
  };
  for (const Bad& b : bad) {
    std::ofstream(dir / "bad.csv") << b.text;
    EXPECT_FALSE(ReadLightCsv(dir / "bad.csv", &rows, &error)) << b.text;
    EXPECT_NE(error.find(dir / "bad.csv"), std::string::npos) << error;
    EXPECT_NE(error.find(b.message), std::string::npos) << error;
  }
}

}  // namespace
}  // namespace ivory
