// The Blender export's data, read back from the script: what Cycles is told must be the scene's
// coefficients, cameras and lights exactly (tests/blender_render_test.sh renders it).
#include "data/blender_export.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "tests/test_scenes.h"

namespace ivory {
namespace {

using nlohmann::json;

// The SCENE literal of a script.
json SceneOf(const std::string& script) {
  const std::string open = "loads(r'''", close = "''')";
  const size_t a = script.find(open);
  const size_t b = script.find(close, a);
  EXPECT_NE(a, std::string::npos);
  EXPECT_NE(b, std::string::npos);
  return json::parse(script.substr(a + open.size(), b - a - open.size()));
}

Scene BallScene() {
  Scene scene;
  scene.cameras.push_back(testing::LookAtCamera("front", {10, 20, 60}, 64, 48, 300));
  scene.cameras[0].cx = 30.5;  // off-centre principal point
  scene.cameras[0].cy = 27.25;
  PointLight light;
  light.name = "key";
  light.position = {30, 40, 60};
  light.intensity = Rgb(3000, 2000, 1000);
  scene.lights.push_back(light);
  const Medium enamel = testing::MakeMedium(Rgb(0.6, 0.8, 1.0), Rgb(0.97, 0.95, 0.93), 0.4, 0, 1);
  const Medium dentin = testing::MakeMedium(Rgb(2.5, 3.0, 3.5), Rgb(0.97, 0.95, 0.93), 0.4, 0, 1);
  scene.teeth.push_back(testing::MakeSphereTooth(4, 2.2, enamel, dentin, 1));
  scene.teeth[0].surface.absorption = Rgb(0.95, 0.9, 0.85);
  return scene;
}

void ExpectRgb(const json& j, const Rgb& c, const std::string& what) {
  ASSERT_EQ(j.size(), 3u) << what;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(j[i].get<double>(), c[i], 1e-12) << what << "[" << i << "]";
}

TEST(BlenderExportTest, CarriesCoefficientsCamerasAndLightsExactly) {
  const Scene scene = BallScene();
  const BlenderExport e = ExportBlenderScript(scene, BlenderExportOptions());
  EXPECT_TRUE(e.warnings.empty()) << e.warnings[0];
  const json s = SceneOf(e.script);
  const Tooth& t = scene.teeth[0];
  const json& tooth = s["teeth"][0];
  ExpectRgb(tooth["enamel"]["scatter"], t.enamel.albedo * t.enamel.sigma_t, "enamel σs");
  ExpectRgb(tooth["enamel"]["absorption"], (1 - t.enamel.albedo) * t.enamel.sigma_t,
            "enamel σa");
  // Cycles adds the dentin object's volume to the enamel's: the excess makes the sum exact.
  ExpectRgb(tooth["dentin_excess"]["scatter"],
            t.dentin.albedo * t.dentin.sigma_t - t.enamel.albedo * t.enamel.sigma_t,
            "dentin excess σs");
  ExpectRgb(tooth["dentin_excess"]["absorption"],
            (1 - t.dentin.albedo) * t.dentin.sigma_t - (1 - t.enamel.albedo) * t.enamel.sigma_t,
            "dentin excess σa");
  EXPECT_DOUBLE_EQ(tooth["enamel"]["g"].get<double>(), 0.4);
  ExpectRgb(tooth["surface"]["absorption"], t.surface.absorption, "absorption");
  EXPECT_DOUBLE_EQ(tooth["surface"]["eta"].get<double>(), t.surface.eta);
  EXPECT_EQ(tooth["enamel_mesh"]["vertices"].size(), 3u * t.enamel_mesh.positions.size());
  EXPECT_EQ(tooth["dentin_mesh"]["triangles"].size(), 3u * t.dentin_mesh.triangles.size());

  const Camera& c = scene.cameras[0];
  const json& cam = s["cameras"][0];
  EXPECT_EQ(cam["name"], "front");
  EXPECT_DOUBLE_EQ(cam["cx"].get<double>(), 30.5);
  EXPECT_DOUBLE_EQ(cam["cy"].get<double>(), 27.25);
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(cam["translation"][i].get<double>(), c.world_to_camera(i, 3));
    for (int j = 0; j < 3; ++j) {
      EXPECT_DOUBLE_EQ(cam["rotation"][3 * i + j].get<double>(), c.world_to_camera(i, j));
    }
  }
  ExpectRgb(s["lights"][0]["intensity"], Rgb(3000, 2000, 1000), "intensity");
  ASSERT_EQ(s["images"].size(), 1u);  // no photos: every camera x light
  EXPECT_EQ(s["images"][0], json::array({"front", "key"}));
}

TEST(BlenderExportTest, DentinAtItsBlendWeights) {
  Scene scene = BallScene();
  Tooth& t = scene.teeth[0];
  t.dentin_modes = testing::StretchModes(t.dentin_mesh, 0.5);
  t.dentin_weights = Eigen::Vector3d(0.4, -0.2, 0.1);
  const json s = SceneOf(ExportBlenderScript(scene, BlenderExportOptions()).script);
  const json& v = s["teeth"][0]["dentin_mesh"]["vertices"];
  for (int i = 0; i < t.dentin_mesh.num_vertices(); ++i) {
    const Eigen::Vector3d& base = t.dentin_mesh.positions[i];
    Eigen::Vector3d p = base;
    for (int k = 0; k < 3; ++k) p += t.dentin_weights[k] * (t.dentin_modes[k].positions[i] - base);
    for (int d = 0; d < 3; ++d) ASSERT_NEAR(v[3 * i + d].get<double>(), p[d], 1e-12) << i;
  }
}

TEST(BlenderExportTest, NamesEveryApproximation) {
  Scene scene = BallScene();
  Tooth& t = scene.teeth[0];
  t.enamel.phase.beta = Rgb::Constant(0.8);  // two lobes: one of the mean cosine
  t.enamel.phase.g2 = Rgb::Constant(-0.3);
  t.dentin.sigma_t = Rgb(0.5, 3.0, 3.5);  // red below the enamel's: clamped
  t.dentin.albedo = Rgb(0.9, 0.9, 0.9);   // the blend is not carried
  const BlenderExport e = ExportBlenderScript(scene, BlenderExportOptions());
  auto mentions = [&](const std::string& what) {
    for (const std::string& w : e.warnings) {
      if (w.find(what) != std::string::npos) return true;
    }
    return false;
  };
  EXPECT_TRUE(mentions("teeth[0].enamel.phase: two HG lobes"));
  EXPECT_TRUE(mentions("scattering σs is below the enamel's"));
  EXPECT_TRUE(mentions("sigmoid blend"));
  const json s = SceneOf(e.script);
  EXPECT_NEAR(s["teeth"][0]["enamel"]["g"].get<double>(), 0.8 * 0.4 + 0.2 * -0.3, 1e-12);
  EXPECT_EQ(s["teeth"][0]["dentin_excess"]["scatter"][0].get<double>(), 0.0);
  for (const std::string& w : e.warnings) {
    EXPECT_NE(e.script.find("# Approximation: " + w), std::string::npos) << w;
  }
}

TEST(BlenderExportTest, QuotesInNamesCannotEndTheScript) {
  Scene scene = BallScene();
  scene.cameras[0].name = "it's '''here";
  const std::string script = ExportBlenderScript(scene, BlenderExportOptions()).script;
  EXPECT_EQ(SceneOf(script)["cameras"][0]["name"], "it's '''here");
}

}  // namespace
}  // namespace ivory
