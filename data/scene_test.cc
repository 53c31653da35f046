#include "data/scene.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "data/file_util.h"
#include "data/image.h"
#include "data/json_reader.h"
#include "data/mesh.h"
#include "tests/test_util.h"

namespace ivory {
namespace {

constexpr int kWidth = 8;
constexpr int kHeight = 6;

// An axis-aligned box, 8 vertices, 12 triangles, counter-clockwise seen from outside.
TriangleMesh Box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, bool uvs = false) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) {
    m.positions.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(),
                             i & 4 ? hi.z() : lo.z());
    if (uvs) m.uvs.emplace_back(0.25 + 0.5 * (i & 1), 0.25 + 0.5 * ((i >> 2) & 1));
  }
  const int quads[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1},
                           {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
  const Eigen::Vector3d center = 0.5 * (lo + hi);
  for (const auto& q : quads) {
    for (Eigen::Vector3i t :
         {Eigen::Vector3i(q[0], q[1], q[2]), Eigen::Vector3i(q[0], q[2], q[3])}) {
      const Eigen::Vector3d& a = m.positions[t[0]];
      const Eigen::Vector3d& b = m.positions[t[1]];
      const Eigen::Vector3d& c = m.positions[t[2]];
      if ((b - a).cross(c - a).dot((a + b + c) / 3 - center) < 0) std::swap(t[1], t[2]);
      m.triangles.push_back(t);
    }
  }
  return m;
}

TriangleMesh Cube(double half, const Eigen::Vector3d& center = Eigen::Vector3d::Zero(),
                  bool uvs = false) {
  return Box(center - Eigen::Vector3d::Constant(half), center + Eigen::Vector3d::Constant(half),
             uvs);
}

TriangleMesh Tetrahedron() {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

Image PhotoPixels(int w, int h) {
  Image im(w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) im.at(x, y, c) = 0.01f * (x + 10 * y) + 0.1f * c;
    }
  }
  return im;
}

// The left column is invalid, every other pixel valid.
Image Mask(int w, int h) {
  Image im(w, h, 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) im.at(x, y, 0) = x == 0 ? 0.f : 1.f;
  }
  return im;
}

Json Rgb3(double a, double b, double c) { return Json::array({a, b, c}); }

Json MediumJsonFor(double scale) {
  Json m = Json::object();
  m["sigma_t"] = Rgb3(2.0 * scale, 2.3 * scale, 0.1 + 0.2);  // 0.30000000000000004
  m["albedo"] = Rgb3(0.995, 0.99, 1.0 / 3.0);
  Json phase = Json::object();
  phase["beta"] = Rgb3(0.9, 0.8, 0.7);
  phase["g1"] = Rgb3(0.6, 0.5, 0.4);
  phase["g2"] = Rgb3(-0.3, -0.2, -0.1);
  m["phase"] = phase;
  return m;
}

class SceneTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string e;
    ASSERT_TRUE(MakeDirectories(dir_ / "meshes", &e)) << e;
    ASSERT_TRUE(MakeDirectories(dir_ / "photos", &e)) << e;
    ASSERT_TRUE(MakeDirectories(dir_ / "masks", &e)) << e;
    ASSERT_TRUE(MakeDirectories(dir_ / "textures", &e)) << e;
    WriteMesh("meshes/enamel.obj", Cube(5));
    WriteMesh("meshes/dentin.obj", Cube(2));
    WriteMesh("meshes/mode_b.obj", Box(Eigen::Vector3d(-2.2, -2, -2), Eigen::Vector3d(2, 2, 2)));
    WriteMesh("meshes/mode_p.obj", Box(Eigen::Vector3d(-2, -2.2, -2), Eigen::Vector3d(2, 2, 2)));
    WriteMesh("meshes/mode_o.obj", Box(Eigen::Vector3d(-2, -2, -2), Eigen::Vector3d(2, 2, 2.3)));
    WriteMesh("meshes/gums.obj", Cube(3, Eigen::Vector3d(0, 0, -7), /*uvs=*/true));
    TriangleMesh cavity;  // an open quad: a diffuse proxy need not be closed
    cavity.positions = {{-20, -20, -30}, {20, -20, -30}, {20, 20, -30}, {-20, 20, -30}};
    cavity.triangles = {{0, 1, 2}, {0, 2, 3}};
    WriteMesh("meshes/cavity.obj", cavity);

    // Broken meshes for the validation tests.
    TriangleMesh open = Cube(5);
    open.triangles.pop_back();
    WriteMesh("meshes/open.obj", open);
    TriangleMesh one_flipped = Cube(5);
    std::swap(one_flipped.triangles[3][1], one_flipped.triangles[3][2]);
    WriteMesh("meshes/one_flipped.obj", one_flipped);
    TriangleMesh inward = Cube(2);
    for (Eigen::Vector3i& t : inward.triangles) std::swap(t[1], t[2]);
    WriteMesh("meshes/inward.obj", inward);
    WriteMesh("meshes/tetra.obj", Tetrahedron());
    WriteMesh("meshes/big_dentin.obj", Cube(6));
    WriteMesh("meshes/offset_dentin.obj", Cube(2, Eigen::Vector3d(4, 0, 0)));
    // The same box as the dentin with vertices 0 and 7 swapped: same shape, wrong vertex order.
    TriangleMesh permuted = Cube(2);
    std::swap(permuted.positions[0], permuted.positions[7]);
    for (Eigen::Vector3i& t : permuted.triangles) {
      for (int k = 0; k < 3; ++k) t[k] = t[k] == 0 ? 7 : t[k] == 7 ? 0 : t[k];
    }
    WriteMesh("meshes/permuted_dentin.obj", permuted);
    // The dentin's triangles listed in another order and from another corner: still B0.
    TriangleMesh reordered = Box(Eigen::Vector3d(-2, -2, -2), Eigen::Vector3d(2.1, 2, 2));
    std::reverse(reordered.triangles.begin(), reordered.triangles.end());
    for (Eigen::Vector3i& t : reordered.triangles) t = Eigen::Vector3i(t[1], t[2], t[0]);
    WriteMesh("meshes/reordered_mode.obj", reordered);

    Image texture(4, 2, 3);
    for (size_t i = 0; i < texture.pixels.size(); ++i) texture.pixels[i] = 0.5f + 0.05f * i / 3;
    WriteImage("textures/gums.exr", texture);
    Image bad_texture = texture;
    bad_texture.at(2, 1, 0) = 0.f;
    WriteImage("textures/zero.exr", bad_texture);

    WriteImage("photos/center_L0.exr", PhotoPixels(kWidth, kHeight));
    WriteImage("photos/center_L1.exr", PhotoPixels(kWidth, kHeight));
    WriteImage("photos/small.exr", PhotoPixels(4, 3));
    Image nan = PhotoPixels(kWidth, kHeight);
    nan.at(3, 2, 1) = std::numeric_limits<float>::quiet_NaN();
    WriteImage("photos/nan.exr", nan);
    Image inf = PhotoPixels(kWidth, kHeight);
    inf.at(5, 4, 2) = std::numeric_limits<float>::infinity();
    WriteImage("photos/inf.exr", inf);
    Image negative = PhotoPixels(kWidth, kHeight);
    negative.at(1, 1, 0) = -0.25f;
    WriteImage("photos/negative.exr", negative);
    Image gray(kWidth, kHeight, 1);
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) gray.at(x, y, 0) = 0.125f * x;
    }
    WriteImage("photos/gray.exr", gray);
    ASSERT_TRUE(WriteMaskPng(dir_ / "masks/center.png", Mask(kWidth, kHeight), &e)) << e;
    ASSERT_TRUE(WriteMaskPng(dir_ / "masks/small.png", Mask(4, 3), &e)) << e;

    base_ = BaseJson();
    ASSERT_TRUE(WriteFileAtomic(dir_ / "scene.json", base_.dump(2), &e)) << e;
  }

  void WriteMesh(const std::string& name, const TriangleMesh& m) {
    std::string e;
    ASSERT_TRUE(WriteObj(dir_ / name, m, &e)) << e;
  }
  void WriteImage(const std::string& name, const Image& im) {
    std::string e;
    ASSERT_TRUE(WriteExr(dir_ / name, im, &e)) << e;
  }

  static Json BaseJson() {
    Json j = Json::object();
    j["format"] = "ivory.scene/1";
    j["units"] = "mm";
    j["render"] = {
        {"max_depth", 12}, {"spp", 3}, {"seed", 18446744073709551615ull}, {"blend_scale", 0.3}};
    const double a = 30.0 * M_PI / 180.0;
    Json camera = Json::object();
    camera["name"] = "center";
    camera["width"] = kWidth;
    camera["height"] = kHeight;
    camera["fx"] = 900.5;
    camera["fy"] = 901.25;
    camera["cx"] = 4.1;
    camera["cy"] = 3.2;
    camera["world_to_camera"] = Json::array({Json::array({std::cos(a), -std::sin(a), 0.0, 1.5}),
                                             Json::array({std::sin(a), std::cos(a), 0.0, -2.0}),
                                             Json::array({0.0, 0.0, 1.0, 300.0})});
    j["cameras"] = Json::array({camera});
    Json l0 = {{"name", "L0"},
               {"position", Rgb3(0.0, -400.0, -900.0)},
               {"intensity", Rgb3(5e5, 4e5, 3e5)}};
    Json l1 = {
        {"name", "L1"}, {"position", Rgb3(100.0, 0.1, -900.0)}, {"intensity", Rgb3(0.0, 1.0, 2.5)}};
    j["lights"] = Json::array({l0, l1});
    Json tooth = Json::object();
    tooth["name"] = "11";
    tooth["enamel_mesh"] = "meshes/enamel.obj";
    tooth["dentin_mesh"] = "meshes/dentin.obj";
    tooth["dentin_modes"] =
        Json::array({"meshes/mode_b.obj", "meshes/mode_p.obj", "meshes/mode_o.obj"});
    tooth["dentin_weights"] = Rgb3(0.25, -0.5, 1e-3);
    tooth["enamel"] = MediumJsonFor(1.0);
    tooth["dentin"] = MediumJsonFor(3.0);
    tooth["surface"] = {{"eta", 1.631}, {"absorption", Rgb3(0.9, 0.8, 0.75)}};
    j["teeth"] = Json::array({tooth});
    Json gums = Json::object();
    gums["name"] = "upper";
    gums["mesh"] = "meshes/gums.obj";
    gums["medium"] = MediumJsonFor(0.5);
    gums["surface"] = {{"eta", 1.33}, {"absorption_texture", "textures/gums.exr"}};
    j["gums"] = Json::array({gums});
    j["diffuse"] = Json::array(
        {{{"name", "cavity"}, {"mesh", "meshes/cavity.obj"}, {"albedo", Rgb3(0.3, 0.1, 0.1)}}});
    j["images"] =
        Json::array({{{"camera", "center"},
                      {"light", "L0"},
                      {"file", "photos/center_L0.exr"},
                      {"mask", "masks/center.png"}},
                     {{"camera", "center"}, {"light", "L1"}, {"file", "photos/center_L1.exr"}}});
    return j;
  }

  // Writes `j` beside the meshes and loads it; "" on success, else the error.
  std::string LoadError(const Json& j, const SceneLoadOptions& options = {}, Scene* out = nullptr) {
    std::string e;
    EXPECT_TRUE(WriteFileAtomic(dir_ / "mutated.json", j.dump(2), &e)) << e;
    Scene s;
    if (!LoadScene(dir_ / "mutated.json", options, &s, &e)) return e.empty() ? "(empty)" : e;
    if (out != nullptr) *out = std::move(s);
    return "";
  }

  TempDir dir_{"ivory-scene-test"};
  Json base_;
};

void ExpectMeshEq(const TriangleMesh& a, const TriangleMesh& b) {
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.uvs, b.uvs);
}

void ExpectMediumEq(const Medium& a, const Medium& b) {
  EXPECT_TRUE((a.sigma_t == b.sigma_t).all());
  EXPECT_TRUE((a.albedo == b.albedo).all());
  EXPECT_TRUE((a.phase.beta == b.phase.beta).all());
  EXPECT_TRUE((a.phase.g1 == b.phase.g1).all());
  EXPECT_TRUE((a.phase.g2 == b.phase.g2).all());
}

void ExpectSurfaceEq(const Surface& a, const Surface& b) {
  EXPECT_EQ(a.eta, b.eta);
  EXPECT_TRUE((a.absorption == b.absorption).all());
  EXPECT_EQ(a.texture_file, b.texture_file);
  EXPECT_EQ(a.texture.width, b.texture.width);
  EXPECT_EQ(a.texture.height, b.texture.height);
  ASSERT_EQ(a.texture.texels.size(), b.texture.texels.size());
  for (size_t i = 0; i < a.texture.texels.size(); ++i) {
    EXPECT_TRUE((a.texture.texels[i] == b.texture.texels[i]).all()) << i;
  }
}

void ExpectImageEq(const Image& a, const Image& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.channels, b.channels);
  EXPECT_EQ(a.pixels, b.pixels);
}

// Every field, exactly (doubles compared with ==: the round trip must be lossless).
void ExpectSceneEq(const Scene& a, const Scene& b) {
  EXPECT_EQ(a.format, b.format);
  EXPECT_EQ(a.units, b.units);
  EXPECT_EQ(a.render.max_depth, b.render.max_depth);
  EXPECT_EQ(a.render.spp, b.render.spp);
  EXPECT_EQ(a.render.seed, b.render.seed);
  EXPECT_EQ(a.render.blend_scale, b.render.blend_scale);
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (size_t i = 0; i < a.cameras.size(); ++i) {
    const Camera &x = a.cameras[i], &y = b.cameras[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.width, y.width);
    EXPECT_EQ(x.height, y.height);
    EXPECT_EQ(x.fx, y.fx);
    EXPECT_EQ(x.fy, y.fy);
    EXPECT_EQ(x.cx, y.cx);
    EXPECT_EQ(x.cy, y.cy);
    EXPECT_EQ(x.world_to_camera, y.world_to_camera);
  }
  ASSERT_EQ(a.lights.size(), b.lights.size());
  for (size_t i = 0; i < a.lights.size(); ++i) {
    EXPECT_EQ(a.lights[i].name, b.lights[i].name);
    EXPECT_EQ(a.lights[i].position, b.lights[i].position);
    EXPECT_TRUE((a.lights[i].intensity == b.lights[i].intensity).all());
  }
  ASSERT_EQ(a.teeth.size(), b.teeth.size());
  for (size_t i = 0; i < a.teeth.size(); ++i) {
    const Tooth &x = a.teeth[i], &y = b.teeth[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.enamel_mesh_file, y.enamel_mesh_file);
    EXPECT_EQ(x.dentin_mesh_file, y.dentin_mesh_file);
    EXPECT_EQ(x.dentin_mode_files, y.dentin_mode_files);
    EXPECT_EQ(x.dentin_weights, y.dentin_weights);
    ExpectMediumEq(x.enamel, y.enamel);
    ExpectMediumEq(x.dentin, y.dentin);
    ExpectSurfaceEq(x.surface, y.surface);
    ExpectMeshEq(x.enamel_mesh, y.enamel_mesh);
    ExpectMeshEq(x.dentin_mesh, y.dentin_mesh);
    ASSERT_EQ(x.dentin_modes.size(), y.dentin_modes.size());
    for (size_t k = 0; k < x.dentin_modes.size(); ++k) {
      ExpectMeshEq(x.dentin_modes[k], y.dentin_modes[k]);
    }
  }
  ASSERT_EQ(a.gums.size(), b.gums.size());
  for (size_t i = 0; i < a.gums.size(); ++i) {
    EXPECT_EQ(a.gums[i].name, b.gums[i].name);
    EXPECT_EQ(a.gums[i].mesh_file, b.gums[i].mesh_file);
    ExpectMediumEq(a.gums[i].medium, b.gums[i].medium);
    ExpectSurfaceEq(a.gums[i].surface, b.gums[i].surface);
    ExpectMeshEq(a.gums[i].mesh, b.gums[i].mesh);
  }
  ASSERT_EQ(a.diffuse.size(), b.diffuse.size());
  for (size_t i = 0; i < a.diffuse.size(); ++i) {
    EXPECT_EQ(a.diffuse[i].name, b.diffuse[i].name);
    EXPECT_EQ(a.diffuse[i].mesh_file, b.diffuse[i].mesh_file);
    EXPECT_TRUE((a.diffuse[i].albedo == b.diffuse[i].albedo).all());
    ExpectMeshEq(a.diffuse[i].mesh, b.diffuse[i].mesh);
  }
  ASSERT_EQ(a.images.size(), b.images.size());
  for (size_t i = 0; i < a.images.size(); ++i) {
    const Photo &x = a.images[i], &y = b.images[i];
    EXPECT_EQ(x.camera, y.camera);
    EXPECT_EQ(x.light, y.light);
    EXPECT_EQ(x.file, y.file);
    EXPECT_EQ(x.mask_file, y.mask_file);
    EXPECT_EQ(x.camera_index, y.camera_index);
    EXPECT_EQ(x.light_index, y.light_index);
    ExpectImageEq(x.image, y.image);
    ExpectImageEq(x.mask, y.mask);
  }
}

bool Contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

TEST_F(SceneTest, LoadsEveryFieldAsWritten) {
  Scene s;
  std::string e;
  ASSERT_TRUE(LoadScene(dir_ / "scene.json", {}, &s, &e)) << e;
  EXPECT_EQ(s.base_dir, dir_.path());
  EXPECT_EQ(s.render.max_depth, 12);
  EXPECT_EQ(s.render.spp, 3);
  EXPECT_EQ(s.render.seed, 18446744073709551615ull);
  EXPECT_EQ(s.render.blend_scale, 0.3);
  ASSERT_EQ(s.cameras.size(), 1u);
  EXPECT_EQ(s.cameras[0].world_to_camera(0, 1), -std::sin(30.0 * M_PI / 180.0));
  EXPECT_EQ(s.cameras[0].world_to_camera(2, 3), 300.0);
  ASSERT_EQ(s.lights.size(), 2u);
  EXPECT_EQ(s.FindLight("L1"), 1);
  EXPECT_EQ(s.FindLight("L2"), -1);
  EXPECT_EQ(s.FindCamera("center"), 0);
  ASSERT_EQ(s.teeth.size(), 1u);
  const Tooth& t = s.teeth[0];
  EXPECT_EQ(t.enamel_mesh_file, "meshes/enamel.obj");  // as written, relative
  EXPECT_EQ(t.enamel.sigma_t[2], 0.1 + 0.2);
  EXPECT_EQ(t.dentin.sigma_t[0], 6.0);
  EXPECT_EQ(t.enamel.albedo[2], 1.0 / 3.0);
  EXPECT_EQ(t.dentin_weights, Eigen::Vector3d(0.25, -0.5, 1e-3));
  EXPECT_EQ(t.enamel_mesh.num_vertices(), 8);
  EXPECT_EQ(t.dentin_mesh.num_triangles(), 12);
  ASSERT_EQ(t.dentin_modes.size(), 3u);
  EXPECT_DOUBLE_EQ(t.dentin_modes[2].positions[7].z(), 2.3);
  EXPECT_TRUE((t.surface.absorption == Rgb(0.9, 0.8, 0.75)).all());
  EXPECT_TRUE(t.surface.texture.empty());
  ASSERT_EQ(s.gums.size(), 1u);
  const Surface& gs = s.gums[0].surface;
  EXPECT_EQ(gs.texture_file, "textures/gums.exr");
  ASSERT_EQ(gs.texture.width, 4);
  ASSERT_EQ(gs.texture.height, 2);
  // Texel (x, y) = data[y * width + x], channels in order.
  const size_t texel = 1 * 4 + 2;
  for (int c = 0; c < 3; ++c) {
    EXPECT_FLOAT_EQ(gs.texture.texels[texel][c], 0.5f + 0.05f * (texel * 3 + c) / 3);
  }
  ASSERT_EQ(s.diffuse.size(), 1u);
  EXPECT_EQ(s.diffuse[0].mesh.num_triangles(), 2);
  ASSERT_EQ(s.images.size(), 2u);
  EXPECT_EQ(s.images[1].camera_index, 0);
  EXPECT_EQ(s.images[1].light_index, 1);
  ExpectImageEq(s.images[0].image, PhotoPixels(kWidth, kHeight));
  ASSERT_EQ(s.images[0].mask.channels, 1);
  ASSERT_EQ(s.images[0].mask.width, kWidth);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) EXPECT_EQ(s.images[0].mask.at(x, y, 0), x == 0 ? 0.f : 1.f);
  }
  EXPECT_EQ(s.images[1].mask.pixels.size(), 0u);  // no mask: every pixel valid
}

TEST_F(SceneTest, RoundTripThroughJsonAndFile) {
  Scene s;
  std::string e;
  ASSERT_TRUE(LoadScene(dir_ / "scene.json", {}, &s, &e)) << e;
  const std::string text = SceneToJson(s);
  Scene again;
  ASSERT_TRUE(ParseScene(text, "roundtrip.json", s.base_dir, {}, &again, &e)) << e;
  ExpectSceneEq(s, again);
  EXPECT_EQ(SceneToJson(again), text);

  ASSERT_TRUE(WriteScene(dir_ / "written.json", s, &e)) << e;
  Scene from_file;
  ASSERT_TRUE(LoadScene(dir_ / "written.json", {}, &from_file, &e)) << e;
  ExpectSceneEq(s, from_file);
}

TEST_F(SceneTest, WrittenLayoutIsTheDocumentedOne) {
  Scene s;
  std::string e;
  ASSERT_TRUE(LoadScene(dir_ / "scene.json", {}, &s, &e)) << e;
  const std::string text = SceneToJson(s);
  // Two-space indentation, documented key order, textured surface written as a file name,
  // paths relative as read.
  EXPECT_EQ(text.rfind("{\n  \"format\": \"ivory.scene/1\",\n  \"units\": \"mm\",\n", 0), 0u)
      << text.substr(0, 80);
  EXPECT_LT(text.find("\"cameras\""), text.find("\"lights\""));
  EXPECT_LT(text.find("\"lights\""), text.find("\"teeth\""));
  EXPECT_LT(text.find("\"diffuse\""), text.find("\"images\""));
  EXPECT_TRUE(Contains(text, "\"absorption_texture\": \"textures/gums.exr\""));
  EXPECT_TRUE(Contains(text, "\"enamel_mesh\": \"meshes/enamel.obj\""));
  EXPECT_TRUE(Contains(text, "0.30000000000000004"));
  const Json parsed = Json::parse(text);
  EXPECT_FALSE(parsed["gums"][0]["surface"].contains("absorption"));
  EXPECT_FALSE(parsed["images"][1].contains("mask"));
  EXPECT_EQ(parsed["render"]["seed"].get<uint64_t>(), 18446744073709551615ull);
}

TEST_F(SceneTest, ProgrammaticSceneRoundTrips) {
  // A scene built in code, with values that need all 17 digits.
  Scene s;
  s.render.seed = 0;
  s.render.blend_scale = std::nextafter(0.25, 1.0);
  Camera c;
  c.name = "cam";
  c.width = 3;
  c.height = 2;
  c.fx = c.fy = 1.0 / 7.0;
  c.cx = -1e-300;
  c.cy = 1e300;
  s.cameras.push_back(c);
  PointLight l;
  l.name = "l";
  l.position = Eigen::Vector3d(M_PI, -M_E, 0.0);
  l.intensity = Rgb(1e-12, 0, 7);
  s.lights.push_back(l);
  Tooth t;
  t.name = "t";
  t.enamel_mesh_file = "e.obj";
  t.dentin_mesh_file = "../d.obj";
  t.enamel.phase.g1 = Rgb(0.99999999999, -0.5, 0);
  t.surface.texture_file = "tex.exr";
  s.teeth.push_back(t);
  Photo p;
  p.camera = "cam";
  p.light = "l";
  s.images.push_back(p);  // empty file: a synthetic template
  SceneLoadOptions no_files;
  no_files.load_meshes = false;
  no_files.load_photos = false;
  Scene again;
  std::string e;
  ASSERT_TRUE(ParseScene(SceneToJson(s), "code.json", "", no_files, &again, &e)) << e;
  s.images[0].camera_index = 0;  // resolved on parse
  s.images[0].light_index = 0;
  ExpectSceneEq(s, again);
}

// The renderer's medium bit sets hold 128 meshes; a scene with more must be refused on load,
// not overrun them (issue 15).
TEST_F(SceneTest, RejectsMoreMeshesThanTheRendererHolds) {
  Json j = base_;
  const size_t teeth = j["teeth"].size(), gums = j["gums"].size();
  const Json first = j["diffuse"][0];
  j["diffuse"] = Json::array();
  for (size_t i = 0; 2 * teeth + gums + j["diffuse"].size() < size_t(kMaxSceneMeshes); ++i) {
    Json d = first;
    d["name"] = "d" + std::to_string(i);
    j["diffuse"].push_back(d);
  }
  SceneLoadOptions no_files;
  no_files.load_meshes = false;
  no_files.load_photos = false;
  EXPECT_EQ(LoadError(j, no_files), "") << "exactly the limit is fine";
  Json more = first;
  more["name"] = "one_too_many";
  j["diffuse"].push_back(more);
  const std::string e = LoadError(j, no_files);
  EXPECT_NE(e.find("mutated.json"), std::string::npos) << e;
  EXPECT_NE(e.find("129 meshes; at most 128"), std::string::npos) << e;
}

TEST_F(SceneTest, NeitherAbsorptionNorTextureMeansClear) {
  Json j = base_;
  j["teeth"][0]["surface"].erase("absorption");
  Scene s;
  ASSERT_EQ(LoadError(j, {}, &s), "");
  EXPECT_TRUE((s.teeth[0].surface.absorption == Rgb::Ones()).all());
  EXPECT_TRUE(s.teeth[0].surface.texture_file.empty());
}

TEST_F(SceneTest, OptionalListsAndKeysMayBeAbsent) {
  Json j = base_;
  for (const char* key : {"units", "render", "teeth", "gums", "diffuse", "images"}) j.erase(key);
  Scene s;
  ASSERT_EQ(LoadError(j, {}, &s), "");
  EXPECT_EQ(s.render.spp, RenderSettings().spp);
  EXPECT_TRUE(s.teeth.empty());
  Json k = base_;
  k["teeth"][0].erase("dentin_modes");
  k["teeth"][0].erase("dentin_weights");
  ASSERT_EQ(LoadError(k, {}, &s), "");
  EXPECT_TRUE(s.teeth[0].dentin_modes.empty());
  EXPECT_EQ(s.teeth[0].dentin_weights, Eigen::Vector3d::Zero());
}

TEST_F(SceneTest, ModeMayListTrianglesInAnotherOrder) {
  Json j = base_;
  j["teeth"][0]["dentin_modes"][2] = "meshes/reordered_mode.obj";
  Scene s;
  ASSERT_EQ(LoadError(j, {}, &s), "");
  EXPECT_EQ(s.teeth[0].dentin_modes[2].positions[1].x(), 2.1);
}

TEST_F(SceneTest, GrayscalePhotoIsReplicatedAndNegativeValuesAreLegal) {
  Json j = base_;
  j["images"][0]["file"] = "photos/negative.exr";
  j["images"][1]["file"] = "photos/gray.exr";
  Scene s;
  ASSERT_EQ(LoadError(j, {}, &s), "");
  EXPECT_EQ(s.images[0].image.at(1, 1, 0), -0.25f);
  ASSERT_EQ(s.images[1].image.channels, 3);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(s.images[1].image.at(5, 2, c), 0.125f * 5);
}

TEST_F(SceneTest, SkipsFilesWhenAsked) {
  Json j = base_;
  j["teeth"][0]["enamel_mesh"] = "meshes/missing.obj";
  j["images"][0]["file"] = "photos/missing.exr";
  SceneLoadOptions none;
  none.load_meshes = false;
  none.load_photos = false;
  Scene s;
  ASSERT_EQ(LoadError(j, none, &s), "");
  EXPECT_EQ(s.teeth[0].enamel_mesh.num_vertices(), 0);
  EXPECT_EQ(s.images[0].image.pixels.size(), 0u);
  EXPECT_EQ(s.images[0].camera_index, 0);  // names are still resolved
  SceneLoadOptions meshes_only;
  meshes_only.load_photos = false;
  EXPECT_TRUE(Contains(LoadError(j, meshes_only), "meshes/missing.obj"));
  SceneLoadOptions photos_only;
  photos_only.load_meshes = false;
  EXPECT_TRUE(Contains(LoadError(j, photos_only), "photos/missing.exr"));
}

TEST_F(SceneTest, PathsAreRelativeToTheSceneFolder) {
  const std::string old_cwd = std::filesystem::current_path().string();
  TempDir elsewhere("ivory-scene-cwd");
  ASSERT_EQ(chdir(elsewhere.path().c_str()), 0);
  Scene s;
  std::string e;
  const bool ok_absolute = LoadScene(dir_ / "scene.json", {}, &s, &e);
  // Relative scene path from the folder above the capture.
  const std::filesystem::path capture(dir_.path());
  ASSERT_EQ(chdir(capture.parent_path().c_str()), 0);
  Scene r;
  std::string e2;
  const std::string relative = (capture.filename() / "scene.json").string();
  const bool ok_relative = LoadScene(relative, {}, &r, &e2);
  ASSERT_EQ(chdir(old_cwd.c_str()), 0);
  ASSERT_TRUE(ok_absolute) << e;
  ASSERT_TRUE(ok_relative) << e2;
  EXPECT_EQ(s.teeth[0].enamel_mesh.num_vertices(), 8);
  EXPECT_EQ(r.base_dir, capture.filename().string());
  EXPECT_EQ(r.teeth[0].enamel_mesh_file, "meshes/enamel.obj");
  ExpectSceneEq(s, r);
}

TEST_F(SceneTest, MissingFileIsNamed) {
  Scene s;
  std::string e;
  EXPECT_FALSE(LoadScene(dir_ / "nope.json", {}, &s, &e));
  EXPECT_TRUE(Contains(e, "nope.json")) << e;
  EXPECT_FALSE(LoadScene(dir_.path(), {}, &s, &e));
  EXPECT_TRUE(Contains(e, "directory")) << e;
}

TEST_F(SceneTest, MalformedJsonReportsLineAndColumn) {
  const std::string text = "{\n  \"format\": \"ivory.scene/1\",\n  \"units\": ,\n}\n";
  std::string e;
  ASSERT_TRUE(WriteFileAtomic(dir_ / "bad.json", text, &e)) << e;
  Scene s;
  s.units = "untouched";
  EXPECT_FALSE(LoadScene(dir_ / "bad.json", {}, &s, &e));
  EXPECT_TRUE(Contains(e, "bad.json: line 3, column 12")) << e;
  EXPECT_EQ(s.units, "untouched");  // no partial result

  // Truncated file: the error is at the end.
  EXPECT_FALSE(ParseScene("{\n\"format\": \"ivory.scene/1\"", "trunc.json", "", {}, &s, &e));
  EXPECT_TRUE(Contains(e, "trunc.json: line 2")) << e;
  // A number too large for a double.
  EXPECT_FALSE(ParseScene("{\"format\": 1e400}", "big.json", "", {}, &s, &e));
  EXPECT_TRUE(Contains(e, "big.json")) << e;
}

TEST_F(SceneTest, DuplicateJsonKeyIsNamed) {
  Scene s;
  std::string e;
  const std::string text =
      R"({"format": "ivory.scene/1", "cameras": [], "lights": [{"name": "a", "position": [0,0,0],
          "intensity": [1,1,1]}, {"name": "b", "name": "c", "position": [0,0,0],
          "intensity": [1,1,1]}]})";
  EXPECT_FALSE(ParseScene(text, "dup.json", "", {}, &s, &e));
  EXPECT_TRUE(Contains(e, "dup.json: lights[1].name: duplicate key")) << e;
}

struct BadCase {
  const char* what;
  std::function<void(Json&)> mutate;
  std::vector<std::string> expected;  // substrings of the error
};

// Runs each case against the valid base scene; each must fail with all its substrings.
void RunCases(const std::string& source, const Json& base, const std::vector<BadCase>& cases,
              const std::function<std::string(const Json&)>& load) {
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.what);
    Json j = base;
    c.mutate(j);
    const std::string e = load(j);
    ASSERT_FALSE(e.empty()) << "loaded although " << c.what;
    EXPECT_EQ(e.rfind(source + ": ", 0), 0u) << e;  // every message starts with the file
    for (const std::string& s : c.expected) EXPECT_TRUE(Contains(e, s)) << e << "\nlacks: " << s;
  }
}

TEST_F(SceneTest, RejectsBadHeaderAndUnknownKeys) {
  RunCases(
      dir_ / "mutated.json", base_,
      {
          {"format missing", [](Json& j) { j.erase("format"); }, {"format: missing"}},
          {"format wrong",
           [](Json& j) { j["format"] = "ivory.scene/2"; },
           {"format = \"ivory.scene/2\""}},
          {"format type", [](Json& j) { j["format"] = 1; }, {"format = 1"}},
          {"units", [](Json& j) { j["units"] = "cm"; }, {"units = \"cm\""}},
          {"top-level array", [](Json& j) { j = Json::array(); }, {"expected an object"}},
          {"top", [](Json& j) { j["colour"] = 1; }, {"colour: unknown key"}},
          {"render", [](Json& j) { j["render"]["sp"] = 1; }, {"render.sp: unknown key"}},
          {"camera", [](Json& j) { j["cameras"][0]["k1"] = 0.1; }, {"cameras[0].k1: unknown key"}},
          {"light", [](Json& j) { j["lights"][1]["power"] = 1; }, {"lights[1].power: unknown key"}},
          {"tooth",
           [](Json& j) { j["teeth"][0]["dentine"] = 1; },
           {"teeth[0].dentine: unknown key"}},
          {"medium",
           [](Json& j) {
             j["teeth"][0]["enamel"].erase("albedo");
             j["teeth"][0]["enamel"]["albdo"] = Rgb3(0.5, 0.5, 0.5);
           },
           {"teeth[0].enamel.albdo: unknown key"}},
          {"phase",
           [](Json& j) { j["teeth"][0]["dentin"]["phase"]["g3"] = 0; },
           {"teeth[0].dentin.phase.g3: unknown key"}},
          {"surface",
           [](Json& j) { j["teeth"][0]["surface"]["roughness"] = 0.1; },
           {"teeth[0].surface.roughness: unknown key"}},
          {"gums", [](Json& j) { j["gums"][0]["color"] = 0; }, {"gums[0].color: unknown key"}},
          {"gums medium",
           [](Json& j) { j["gums"][0]["medium"]["sigma_s"] = 0; },
           {"gums[0].medium.sigma_s: unknown key"}},
          {"diffuse",
           [](Json& j) { j["diffuse"][0]["albedo_texture"] = "x"; },
           {"diffuse[0].albedo_texture: unknown key"}},
          {"image",
           [](Json& j) { j["images"][1]["masks"] = "m.png"; },
           {"images[1].masks: unknown key"}},
      },
      [this](const Json& j) { return LoadError(j); });
}

TEST_F(SceneTest, RejectsWrongTypesAndLengths) {
  RunCases(
      dir_ / "mutated.json", base_,
      {
          {"string for triple",
           [](Json& j) { j["teeth"][0]["enamel"]["sigma_t"] = "abc"; },
           {"teeth[0].enamel.sigma_t = \"abc\""}},
          {"string element",
           [](Json& j) { j["teeth"][0]["enamel"]["sigma_t"][1] = "2"; },
           {"teeth[0].enamel.sigma_t[1] = \"2\": expected a number"}},
          {"single number for triple",
           [](Json& j) { j["teeth"][0]["enamel"]["sigma_t"] = 2.0; },
           {"teeth[0].enamel.sigma_t = 2.0", "single number"}},
          {"single number for intensity",
           [](Json& j) { j["lights"][0]["intensity"] = 5; },
           {"lights[0].intensity = 5", "single number"}},
          {"single number for albedo",
           [](Json& j) { j["teeth"][0]["enamel"]["albedo"] = 0.5; },
           {"teeth[0].enamel.albedo = 0.5", "single number"}},
          {"pair for triple",
           [](Json& j) {
             j["teeth"][0]["enamel"]["albedo"] = Json::array({0.5, 0.5});
           },
           {"teeth[0].enamel.albedo = [0.5,0.5]", "got 2"}},
          {"four for triple",
           [](Json& j) { j["gums"][0]["medium"]["phase"]["beta"].push_back(0.5); },
           {"gums[0].medium.phase.beta = [0.9,0.8,0.7,0.5]", "got 4"}},
          {"object for array",
           [](Json& j) { j["cameras"] = Json::object(); },
           {"cameras = {}: expected an array"}},
          {"array for object",
           [](Json& j) { j["teeth"][0]["enamel"] = Json::array(); },
           {"teeth[0].enamel = []: expected an object"}},
          {"string width",
           [](Json& j) { j["cameras"][0]["width"] = "8"; },
           {"cameras[0].width = \"8\": expected an integer"}},
          {"fractional height",
           [](Json& j) { j["cameras"][0]["height"] = 2.5; },
           {"cameras[0].height = 2.5: expected an integer"}},
          {"number for name",
           [](Json& j) { j["lights"][0]["name"] = 3; },
           {"lights[0].name = 3: expected a string"}},
          {"empty name",
           [](Json& j) { j["cameras"][0]["name"] = ""; },
           {"cameras[0].name = \"\": must not be empty"}},
          {"bool for eta",
           [](Json& j) { j["teeth"][0]["surface"]["eta"] = true; },
           {"teeth[0].surface.eta = true: expected a number"}},
          {"null seed", [](Json& j) { j["render"]["seed"] = nullptr; }, {"render.seed = null"}},
          {"two matrix rows",
           [](Json& j) { j["cameras"][0]["world_to_camera"].erase(2); },
           {"cameras[0].world_to_camera = ", "3 rows of 4"}},
          {"matrix row of 3",
           [](Json& j) { j["cameras"][0]["world_to_camera"][1].erase(3); },
           {"cameras[0].world_to_camera[1] = ", "got 3"}},
          {"position of 2",
           [](Json& j) { j["lights"][1]["position"].erase(2); },
           {"lights[1].position = [100.0,0.1]", "got 2"}},
          {"two dentin modes",
           [](Json& j) { j["teeth"][0]["dentin_modes"].erase(2); },
           {"teeth[0].dentin_modes = [\"meshes/mode_b.obj\",\"meshes/mode_p.obj\"]", "array of 3"}},
          {"number as dentin mode",
           [](Json& j) { j["teeth"][0]["dentin_modes"][1] = 2; },
           {"teeth[0].dentin_modes[1] = 2: expected a string"}},
          {"two dentin weights",
           [](Json& j) { j["teeth"][0]["dentin_weights"].erase(0); },
           {"teeth[0].dentin_weights = [-0.5,0.001]", "got 2"}},
          {"object for images",
           [](Json& j) { j["images"] = "all"; },
           {"images = \"all\": expected an array"}},
      },
      [this](const Json& j) { return LoadError(j); });
}

TEST_F(SceneTest, RejectsOutOfRangeValues) {
  RunCases(dir_ / "mutated.json", base_,
           {
               {"sigma_t 0",
                [](Json& j) { j["teeth"][0]["enamel"]["sigma_t"][0] = 0.0; },
                {"teeth[0].enamel.sigma_t[0] = 0.0: out of range (0, inf)"}},
               {"sigma_t negative",
                [](Json& j) { j["gums"][0]["medium"]["sigma_t"][2] = -1; },
                {"gums[0].medium.sigma_t[2] = -1: out of range"}},
               {"albedo 1.5",
                [](Json& j) { j["teeth"][0]["enamel"]["albedo"][2] = 1.5; },
                {"teeth[0].enamel.albedo[2] = 1.5: out of range [0, 1]"}},
               {"albedo negative",
                [](Json& j) { j["teeth"][0]["dentin"]["albedo"][0] = -0.01; },
                {"teeth[0].dentin.albedo[0] = -0.01: out of range [0, 1]"}},
               {"beta -0.1",
                [](Json& j) { j["teeth"][0]["dentin"]["phase"]["beta"][1] = -0.1; },
                {"teeth[0].dentin.phase.beta[1] = -0.1: out of range [0, 1]"}},
               {"beta 1.01",
                [](Json& j) { j["teeth"][0]["dentin"]["phase"]["beta"][0] = 1.01; },
                {"teeth[0].dentin.phase.beta[0] = 1.01"}},
               {"g1 1.0",
                [](Json& j) { j["teeth"][0]["enamel"]["phase"]["g1"][0] = 1.0; },
                {"teeth[0].enamel.phase.g1[0] = 1.0: out of range (-1, 1)"}},
               {"g2 -1.0",
                [](Json& j) { j["gums"][0]["medium"]["phase"]["g2"][2] = -1.0; },
                {"gums[0].medium.phase.g2[2] = -1.0: out of range (-1, 1)"}},
               {"absorption 0",
                [](Json& j) { j["teeth"][0]["surface"]["absorption"][1] = 0.0; },
                {"teeth[0].surface.absorption[1] = 0.0: out of range (0, 1]"}},
               {"absorption 1.1",
                [](Json& j) { j["teeth"][0]["surface"]["absorption"][0] = 1.1; },
                {"teeth[0].surface.absorption[0] = 1.1: out of range (0, 1]"}},
               {"eta 0.9",
                [](Json& j) { j["teeth"][0]["surface"]["eta"] = 0.9; },
                {"teeth[0].surface.eta = 0.9: out of range [1, inf)"}},
               {"width 0",
                [](Json& j) { j["cameras"][0]["width"] = 0; },
                {"cameras[0].width = 0: out of range"}},
               {"height -3",
                [](Json& j) { j["cameras"][0]["height"] = -3; },
                {"cameras[0].height = -3: out of range"}},
               {"fx 0",
                [](Json& j) { j["cameras"][0]["fx"] = 0.0; },
                {"cameras[0].fx = 0.0: out of range (0, inf)"}},
               {"fy -1",
                [](Json& j) { j["cameras"][0]["fy"] = -1.0; },
                {"cameras[0].fy = -1.0: out of range"}},
               {"max_depth 0",
                [](Json& j) { j["render"]["max_depth"] = 0; },
                {"render.max_depth = 0: out of range"}},
               {"spp 0", [](Json& j) { j["render"]["spp"] = 0; }, {"render.spp = 0: out of range"}},
               {"seed -1",
                [](Json& j) { j["render"]["seed"] = -1; },
                {"render.seed = -1: out of range"}},
               {"blend_scale 0",
                [](Json& j) { j["render"]["blend_scale"] = 0.0; },
                {"render.blend_scale = 0.0: out of range (0, inf)"}},
               {"intensity negative",
                [](Json& j) { j["lights"][1]["intensity"][0] = -1.0; },
                {"lights[1].intensity[0] = -1.0: out of range [0, inf)"}},
               {"diffuse albedo",
                [](Json& j) { j["diffuse"][0]["albedo"][1] = 1.2; },
                {"diffuse[0].albedo[1] = 1.2: out of range [0, 1]"}},
               {"not orthonormal",
                [](Json& j) { j["cameras"][0]["world_to_camera"][2][2] = 1.00001; },
                {"cameras[0].world_to_camera = ", "not orthonormal"}},
               {"reflection",
                [](Json& j) { j["cameras"][0]["world_to_camera"][2][2] = -1.0; },
                {"cameras[0].world_to_camera = ", "determinant -1"}},
               {"weights without modes",
                [](Json& j) { j["teeth"][0].erase("dentin_modes"); },
                {"teeth[0].dentin_weights = [0.25,-0.5,0.001]", "dentin_modes"}},
           },
           [this](const Json& j) { return LoadError(j); });
}

TEST_F(SceneTest, AcceptsRangeBoundaries) {
  // The closed ends of every interval are legal; a rotation off by 1e-9 is still orthonormal.
  Json j = base_;
  j["teeth"][0]["enamel"]["albedo"] = Rgb3(0.0, 1.0, 1.0);
  j["teeth"][0]["dentin"]["phase"]["beta"] = Rgb3(0.0, 1.0, 0.5);
  j["teeth"][0]["surface"]["eta"] = 1.0;
  j["teeth"][0]["surface"]["absorption"] = Rgb3(1.0, 1e-300, 1.0);
  j["lights"][0]["intensity"] = Rgb3(0.0, 0.0, 0.0);
  j["cameras"][0]["world_to_camera"][2][2] = 1.0 + 1e-9;
  j["render"]["seed"] = 0;
  j["render"]["max_depth"] = 1.0;  // an integral number is an integer
  Scene s;
  ASSERT_EQ(LoadError(j, {}, &s), "");
  EXPECT_EQ(s.render.max_depth, 1);
  EXPECT_EQ(s.render.seed, 0u);
}

TEST_F(SceneTest, RejectsMissingRequiredKeys) {
  auto erase = [](std::function<Json&(Json&)> at, const char* key) {
    return [at, key](Json& j) { at(j).erase(key); };
  };
  auto camera = [](Json& j) -> Json& { return j["cameras"][0]; };
  auto light = [](Json& j) -> Json& { return j["lights"][0]; };
  auto tooth = [](Json& j) -> Json& { return j["teeth"][0]; };
  auto medium = [](Json& j) -> Json& { return j["teeth"][0]["enamel"]; };
  auto phase = [](Json& j) -> Json& { return j["teeth"][0]["dentin"]["phase"]; };
  auto surface = [](Json& j) -> Json& { return j["teeth"][0]["surface"]; };
  auto gums = [](Json& j) -> Json& { return j["gums"][0]; };
  auto diffuse = [](Json& j) -> Json& { return j["diffuse"][0]; };
  auto image = [](Json& j) -> Json& { return j["images"][0]; };
  std::vector<BadCase> cases;
  auto add = [&](std::function<Json&(Json&)> at, const char* key, std::string path) {
    cases.push_back({key, erase(at, key), {path + ": missing"}});
  };
  for (const char* k : {"name", "width", "height", "fx", "fy", "cx", "cy", "world_to_camera"}) {
    add(camera, k, std::string("cameras[0].") + k);
  }
  for (const char* k : {"name", "position", "intensity"})
    add(light, k, std::string("lights[0].") + k);
  for (const char* k : {"name", "enamel_mesh", "dentin_mesh", "enamel", "dentin", "surface"}) {
    add(tooth, k, std::string("teeth[0].") + k);
  }
  for (const char* k : {"sigma_t", "albedo", "phase"})
    add(medium, k, std::string("teeth[0].enamel.") + k);
  for (const char* k : {"beta", "g1", "g2"})
    add(phase, k, std::string("teeth[0].dentin.phase.") + k);
  add(surface, "eta", "teeth[0].surface.eta");
  for (const char* k : {"name", "mesh", "medium", "surface"})
    add(gums, k, std::string("gums[0].") + k);
  for (const char* k : {"name", "mesh", "albedo"}) add(diffuse, k, std::string("diffuse[0].") + k);
  for (const char* k : {"camera", "light", "file"}) add(image, k, std::string("images[0].") + k);
  cases.push_back({"both absorption and texture",
                   [](Json& j) { j["teeth"][0]["surface"]["absorption_texture"] = "t.exr"; },
                   {"teeth[0].surface: ", "not both"}});
  RunCases(dir_ / "mutated.json", base_, cases, [this](const Json& j) { return LoadError(j); });
}

TEST_F(SceneTest, RejectsDuplicateAndDanglingNames) {
  RunCases(dir_ / "mutated.json", base_,
           {
               {"duplicate camera",
                [](Json& j) { j["cameras"].push_back(j["cameras"][0]); },
                {"cameras[1].name = \"center\": duplicate of cameras[0].name"}},
               {"duplicate light",
                [](Json& j) { j["lights"][1]["name"] = "L0"; },
                {"lights[1].name = \"L0\": duplicate of lights[0].name"}},
               {"duplicate tooth",
                [](Json& j) { j["teeth"].push_back(j["teeth"][0]); },
                {"teeth[1].name = \"11\": duplicate of teeth[0].name"}},
               {"dangling camera",
                [](Json& j) { j["images"][1]["camera"] = "left"; },
                {"images[1].camera = \"left\": no camera", "center"}},
               {"dangling light",
                [](Json& j) { j["images"][0]["light"] = "L7"; },
                {"images[0].light = \"L7\": no light", "L0, L1"}},
           },
           [this](const Json& j) { return LoadError(j); });
}

TEST_F(SceneTest, RejectsBadMeshes) {
  RunCases(
      dir_ / "mutated.json", base_,
      {
          {"missing mesh",
           [](Json& j) { j["diffuse"][0]["mesh"] = "meshes/nope.obj"; },
           {"diffuse[0].mesh = \"meshes/nope.obj\"", "nope.obj"}},
          {"enamel not closed",
           [](Json& j) { j["teeth"][0]["enamel_mesh"] = "meshes/open.obj"; },
           {"teeth[0].enamel_mesh = \"meshes/open.obj\"", "/meshes/open.obj", "closed"}},
          {"gums inconsistently oriented",
           [](Json& j) { j["gums"][0]["mesh"] = "meshes/one_flipped.obj"; },
           {"gums[0].mesh = \"meshes/one_flipped.obj\"", "/meshes/one_flipped.obj",
            "consistently oriented"}},
          {"dentin facing inward",
           [](Json& j) { j["teeth"][0]["dentin_mesh"] = "meshes/inward.obj"; },
           {"teeth[0].dentin_mesh = \"meshes/inward.obj\"", "not positive"}},
          {"mode vertex count",
           [](Json& j) { j["teeth"][0]["dentin_modes"][1] = "meshes/tetra.obj"; },
           {"teeth[0].dentin_modes[1] = \"meshes/tetra.obj\"", "/meshes/tetra.obj has 4 vertices",
            "/meshes/dentin.obj has 8"}},
          {"mode vertex order",
           [](Json& j) { j["teeth"][0]["dentin_modes"][0] = "meshes/permuted_dentin.obj"; },
           {"teeth[0].dentin_modes[0] = \"meshes/permuted_dentin.obj\"", "connectivity differs",
            "/meshes/dentin.obj"}},
          {"dentin bigger than enamel",
           [](Json& j) { j["teeth"][0]["dentin_mesh"] = "meshes/big_dentin.obj"; },
           {"teeth[0].dentin_mesh = \"meshes/big_dentin.obj\"", "tooth \"11\"", "not inside",
            "/meshes/enamel.obj"}},
          {"dentin crossing the enamel",
           [](Json& j) { j["teeth"][0]["dentin_mesh"] = "meshes/offset_dentin.obj"; },
           {"teeth[0].dentin_mesh = \"meshes/offset_dentin.obj\"", "not inside"}},
          {"texture without UVs",
           [](Json& j) {
             j["teeth"][0]["surface"].erase("absorption");
             j["teeth"][0]["surface"]["absorption_texture"] = "textures/gums.exr";
           },
           {"teeth[0].surface.absorption_texture = \"textures/gums.exr\"", "no UVs"}},
          {"texel 0",
           [](Json& j) { j["gums"][0]["surface"]["absorption_texture"] = "textures/zero.exr"; },
           {"gums[0].surface.absorption_texture = \"textures/zero.exr\"", "texel (2, 1) channel 0",
            "out of range (0, 1]"}},
          {"missing texture",
           [](Json& j) { j["gums"][0]["surface"]["absorption_texture"] = "textures/none.exr"; },
           {"gums[0].surface.absorption_texture = \"textures/none.exr\"", "none.exr"}},
      },
      [this](const Json& j) { return LoadError(j); });
}

TEST_F(SceneTest, RejectsBadPhotos) {
  RunCases(dir_ / "mutated.json", base_,
           {
               {"missing photo",
                [](Json& j) { j["images"][1]["file"] = "photos/none.exr"; },
                {"images[1].file = \"photos/none.exr\"", "none.exr"}},
               {"photo resolution",
                [](Json& j) { j["images"][0]["file"] = "photos/small.exr"; },
                {"images[0].file = \"photos/small.exr\"", "/photos/small.exr", "4x3",
                 "camera \"center\" (8x6)"}},
               {"mask resolution",
                [](Json& j) { j["images"][0]["mask"] = "masks/small.png"; },
                {"images[0].mask = \"masks/small.png\"", "/masks/small.png", "4x3", "8x6"}},
               {"NaN pixel",
                [](Json& j) { j["images"][1]["file"] = "photos/nan.exr"; },
                {"images[1].file = \"photos/nan.exr\"", "/photos/nan.exr",
                 "pixel (3, 2) channel 1 = nan"}},
               {"Inf pixel",
                [](Json& j) { j["images"][0]["file"] = "photos/inf.exr"; },
                {"images[0].file = \"photos/inf.exr\"", "pixel (5, 4) channel 2 = inf"}},
               {"mask that is not an image",
                [](Json& j) { j["images"][0]["mask"] = "meshes/enamel.obj"; },
                {"images[0].mask = \"meshes/enamel.obj\"", "enamel.obj"}},
           },
           [this](const Json& j) { return LoadError(j); });
}

}  // namespace
}  // namespace ivory
