// The glTF export read back: by Assimp (what an engine's importer sees) and as JSON (the
// structure the glTF 2.0 specification requires, and the attenuation it encodes).
#include "data/gltf_export.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include <assimp/Importer.hpp>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>

#include "data/file_util.h"
#include "tests/test_scenes.h"
#include "tests/test_util.h"

namespace ivory {
namespace {

using nlohmann::json;

Scene ExportScene() {
  Scene scene;
  scene.cameras.push_back(testing::LookAtCamera("front", {10, 20, 60}, 64, 48, 300));
  PointLight light;
  light.name = "key";
  light.position = {30, 40, 60};
  light.intensity = Rgb::Constant(1000);
  scene.lights.push_back(light);
  scene.teeth.push_back(testing::MakeSphereTooth(
      4, 2.2, testing::MakeMedium(Rgb(0.6, 0.8, 1.0), Rgb(0.97, 0.95, 0.93)),
      testing::MakeMedium(Rgb(2.5, 3.0, 3.5), Rgb(0.9, 0.85, 0.8)), 1));
  scene.teeth[0].surface.absorption = Rgb(0.95, 0.9, 0.85);
  DiffuseObject backdrop;
  backdrop.name = "backdrop";
  backdrop.mesh = testing::MakeBox({-30, -30, -14}, {30, 30, -12});
  backdrop.albedo = Rgb(0.5, 0.6, 0.7);
  scene.diffuse.push_back(backdrop);
  return scene;
}

TEST(GltfExportTest, EffectiveTransportCoefficientOfDiffusionTheory) {
  Medium m = testing::MakeMedium(Rgb(2, 2, 2), Rgb(0.9, 0.5, 0.0), 0.6, -0.3, 0.8);
  // mean cosine 0.8 · 0.6 + 0.2 · (−0.3) = 0.42; σa = 0.2, 1, 2; σs = 1.8, 1, 0.
  const Rgb s = EffectiveTransportCoefficient(m);
  EXPECT_NEAR(s[0], std::sqrt(3 * 0.2 * (0.2 + 1.8 * 0.58)), 1e-12);
  EXPECT_NEAR(s[1], std::sqrt(3 * 1.0 * (1.0 + 1.0 * 0.58)), 1e-12);
  EXPECT_NEAR(s[2], std::sqrt(3.0) * 2, 1e-12);  // a pure absorber: sqrt(3) σa
}

TEST(GltfExportTest, AssimpReadsTheMeshesInMetres) {
  const Scene scene = ExportScene();
  const GltfExport e = ExportGltf(scene, "scene.bin");
  TempDir dir("gltf");
  std::string error;
  ASSERT_TRUE(WriteFileAtomic(dir / "scene.bin", e.bin, &error)) << error;
  ASSERT_TRUE(WriteFileAtomic(dir / "scene.gltf", e.json, &error)) << error;
  Assimp::Importer importer;
  const aiScene* s = importer.ReadFile(dir / "scene.gltf", 0);
  ASSERT_NE(s, nullptr) << importer.GetErrorString();
  ASSERT_EQ(s->mNumMeshes, 3u);  // enamel, dentin, backdrop
  const TriangleMesh* meshes[] = {&scene.teeth[0].enamel_mesh, &scene.teeth[0].dentin_mesh,
                                  &scene.diffuse[0].mesh};
  for (unsigned i = 0; i < 3; ++i) {
    const aiMesh* m = s->mMeshes[i];
    ASSERT_EQ(m->mNumVertices, unsigned(meshes[i]->num_vertices())) << i;
    ASSERT_EQ(m->mNumFaces, unsigned(meshes[i]->num_triangles())) << i;
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      for (int k = 0; k < 3; ++k) {
        ASSERT_NEAR(m->mVertices[v][k], meshes[i]->positions[v][k] * 1e-3, 1e-7) << i;
      }
    }
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      ASSERT_EQ(m->mFaces[f].mNumIndices, 3u);
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(int(m->mFaces[f].mIndices[k]), meshes[i]->triangles[f][k]);
      }
    }
  }
  aiString name;
  s->mMaterials[s->mMeshes[0]->mMaterialIndex]->Get(AI_MATKEY_NAME, name);
  EXPECT_STREQ(name.C_Str(), "sphere_enamel");
  EXPECT_EQ(s->mNumCameras, 1u);
}

TEST(GltfExportTest, StructureAndAttenuationAsTheSpecificationReadsThem) {
  const Scene scene = ExportScene();
  const GltfExport e = ExportGltf(scene, "scene.bin");
  const json doc = json::parse(e.json);
  EXPECT_EQ(doc["asset"]["version"], "2.0");
  EXPECT_EQ(doc["buffers"][0]["byteLength"].get<size_t>(), e.bin.size());
  for (const json& view : doc["bufferViews"]) {
    EXPECT_EQ(view["byteOffset"].get<size_t>() % 4, 0u);
    EXPECT_LE(view["byteOffset"].get<size_t>() + view["byteLength"].get<size_t>(), e.bin.size());
  }
  // POSITION accessors carry the exact min and max of their floats (required by the spec).
  for (const json& mesh : doc["meshes"]) {
    const json& acc = doc["accessors"][mesh["primitives"][0]["attributes"]["POSITION"].get<int>()];
    const json& view = doc["bufferViews"][acc["bufferView"].get<int>()];
    const size_t offset = view["byteOffset"];
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t v = 0; v < acc["count"].get<size_t>(); ++v) {
      for (int k = 0; k < 3; ++k) {
        float x;
        std::memcpy(&x, e.bin.data() + offset + (3 * v + k) * sizeof(float), sizeof x);
        lo[k] = std::min(lo[k], x);
        hi[k] = std::max(hi[k], x);
      }
    }
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(acc["min"][k].get<float>(), lo[k]);
      EXPECT_EQ(acc["max"][k].get<float>(), hi[k]);
    }
  }
  // attenuationColor^(x / attenuationDistance) = exp(−σ_tr x), x in metres.
  const Tooth& t = scene.teeth[0];
  const Medium* media[] = {&t.enamel, &t.dentin};
  for (int i = 0; i < 2; ++i) {
    const json& volume = doc["materials"][i]["extensions"]["KHR_materials_volume"];
    const Rgb sigma_per_m = EffectiveTransportCoefficient(*media[i]) * 1e3;
    for (int c = 0; c < 3; ++c) {
      const double colour = volume["attenuationColor"][c];
      EXPECT_NEAR(-std::log(colour) / volume["attenuationDistance"].get<double>(), sigma_per_m[c],
                  1e-9 * sigma_per_m[c]);
    }
    EXPECT_GT(volume["thicknessFactor"].get<double>(), 0);
    EXPECT_EQ(doc["materials"][i]["extensions"]["KHR_materials_transmission"]
                 ["transmissionFactor"], 1.0);
  }
  EXPECT_DOUBLE_EQ(doc["materials"][0]["extensions"]["KHR_materials_ior"]["ior"].get<double>(),
                   t.surface.eta);
  EXPECT_DOUBLE_EQ(doc["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"][1].get<double>(),
                   0.9);
  // The camera: its node's matrix maps the camera's −Z axis to its viewing direction.
  const json& cam_node = doc["nodes"][3];
  ASSERT_TRUE(cam_node.contains("camera"));
  const Camera& c = scene.cameras[0];
  const Eigen::Vector3d forward = c.world_to_camera.leftCols<3>().row(2).transpose();
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(-cam_node["matrix"][8 + k].get<double>(), forward[k], 1e-12);  // column 2
  }
  EXPECT_NEAR(doc["cameras"][0]["perspective"]["yfov"].get<double>(),
              2 * std::atan(48 / (2 * 300.0)), 1e-12);
}

}  // namespace
}  // namespace ivory
