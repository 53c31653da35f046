// ivory_prepare's command line: the written tooth passes the scene validator, --into merges it
// into a scene, and each bad input exits 2 naming the file and the problem, writing nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "data/file_util.h"
#include "data/image.h"
#include "data/json_reader.h"
#include "data/scene.h"
#include "prepare/solid_check.h"
#include "prepare/test_scan.h"
#include "prepare/test_solids.h"
#include "tests/test_util.h"

namespace ivory {
namespace {

using namespace test_solids;

const std::string kPrepare = std::string(IVORY_BINARY_DIR) + "/prepare/ivory_prepare";

TriangleMesh Scaled(TriangleMesh m, double s) {
  for (Eigen::Vector3d& p : m.positions) p *= s;
  return m;
}

class PrepareCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(WriteBinaryStl(dir_ / "enamel.stl", EnamelSolid()));
    ASSERT_TRUE(WriteAsciiStl(dir_ / "dentin.stl", DentinSolid()));
    ASSERT_TRUE(WriteAsciiPly(dir_ / "pulp.ply", PulpSolid()));
  }
  std::string Solids() const {
    return " --enamel_solid=" + dir_ / "enamel.stl" + " --dentin_solid=" + dir_ / "dentin.stl";
  }
  TempDir dir_{"prepare-cli"};
};

TEST_F(PrepareCliTest, WritesAToothTheValidatorAccepts) {
  const std::string out = dir_ / "out";
  const CommandResult r =
      RunCommand(kPrepare + Solids() + " --pulp_solid=" + dir_ / "pulp.ply" + " --out=" + out);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("dentin volume"), std::string::npos) << r.output;
  // tooth.json is one teeth[] entry: pasted into a scene, the scene loads with its meshes.
  Json entry;
  std::string error;
  ASSERT_TRUE(ParseJsonText(Slurp(out + "/tooth.json"), "tooth.json", &entry, &error)) << error;
  EXPECT_EQ(entry["name"], "11");
  EXPECT_EQ(entry["dentin_modes"].size(), 3u);
  Json scene = Json::object();
  scene["format"] = "ivory.scene/1";
  scene["teeth"] = Json::array({entry});
  Scene loaded;
  SceneLoadOptions o;
  o.load_photos = false;
  ASSERT_TRUE(ParseScene(scene.dump(), "pasted", out, o, &loaded, &error)) << error;
  ASSERT_EQ(loaded.teeth.size(), 1u);
  EXPECT_EQ(loaded.teeth[0].dentin_modes.size(), 3u);
  // The report: the volume the clearance took.
  Json report;
  ASSERT_TRUE(ParseJsonText(Slurp(out + "/prepare_report.json"), "report", &report, &error));
  EXPECT_LT(report["dentin_volume_change_by_clearance_mm3"].get<double>(), 0);
  EXPECT_EQ(report["dentin_inner_shells_filled"], 1);
  EXPECT_EQ(report["dentin_genus"], 0);

  // --into: the tooth joins a scene elsewhere; the scene's own paths still resolve.
  Scene base = loaded;
  base.teeth[0].name = "21";
  base.teeth[0].enamel_mesh_file = "meshes/21_enamel.obj";
  base.teeth[0].dentin_mesh_file = "meshes/21_dentin.obj";
  base.teeth[0].dentin_mode_files.clear();
  base.teeth[0].dentin_modes.clear();
  const std::string base_dir = dir_ / "base";
  ASSERT_TRUE(MakeDirectories(base_dir + "/meshes", &error));
  ASSERT_TRUE(WriteObj(base_dir + "/meshes/21_enamel.obj", loaded.teeth[0].enamel_mesh, &error));
  ASSERT_TRUE(WriteObj(base_dir + "/meshes/21_dentin.obj", loaded.teeth[0].dentin_mesh, &error));
  ASSERT_TRUE(WriteScene(base_dir + "/scene.json", base, &error)) << error;
  const std::string merged_dir = dir_ / "merged";
  const CommandResult m =
      RunCommand(kPrepare + Solids() + " --name=11 --modes=false --out=" + merged_dir +
                 " --into=" + base_dir + "/scene.json");
  ASSERT_EQ(m.status, 0) << m.output;
  Scene merged;
  ASSERT_TRUE(LoadScene(merged_dir + "/scene.json", o, &merged, &error)) << error;
  ASSERT_EQ(merged.teeth.size(), 2u);
  EXPECT_EQ(merged.teeth[0].name, "21");
  EXPECT_EQ(merged.teeth[0].enamel_mesh_file, "../base/meshes/21_enamel.obj");
  EXPECT_EQ(merged.teeth[1].name, "11");
  EXPECT_TRUE(merged.teeth[1].dentin_mode_files.empty());
}

TEST_F(PrepareCliTest, BadInputExitsTwoNamingTheFileAndTheProblem) {
  TriangleMesh open = EnamelSolid();
  open.triangles.pop_back();
  ASSERT_TRUE(WriteAsciiStl(dir_ / "open.stl", open));
  TriangleMesh inverted = DentinSolid();
  for (Eigen::Vector3i& t : inverted.triangles) std::swap(t[1], t[2]);
  ASSERT_TRUE(WriteAsciiPly(dir_ / "inverted.ply", inverted));
  ASSERT_TRUE(WriteAsciiStl(dir_ / "metres.stl", Scaled(EnamelSolid(), 0.001)));
  ASSERT_TRUE(WriteAsciiStl(dir_ / "micrometres.stl", Scaled(DentinSolid(), 1000)));
  std::ofstream(dir_ / "empty.stl").close();
  TriangleMesh crossing = DentinSolid(false);
  const TriangleMesh shifted = Scaled(PulpSolid(), 1.0);
  const int base = crossing.num_vertices();
  for (const Eigen::Vector3d& p : shifted.positions) {
    crossing.positions.push_back(p + Eigen::Vector3d(3.0, 0, 0));  // pokes out of the root
  }
  for (const Eigen::Vector3i& t : shifted.triangles) {
    crossing.triangles.push_back(t + Eigen::Vector3i::Constant(base));
  }
  ASSERT_TRUE(WriteAsciiStl(dir_ / "crossing.stl", crossing));
  TriangleMesh apart = DentinSolid();
  for (Eigen::Vector3d& p : apart.positions) p.z() -= 0.5;
  ASSERT_TRUE(WriteAsciiStl(dir_ / "apart.stl", apart));

  const std::string enamel = " --enamel_solid=" + dir_ / "enamel.stl";
  const std::string dentin = " --dentin_solid=" + dir_ / "dentin.stl";
  struct Case {
    std::string args, file, problem;
  } cases[] = {
      {" --enamel_solid=" + dir_ / "open.stl" + dentin, "open.stl", "not closed: 3 open edges"},
      {enamel + " --dentin_solid=" + dir_ / "inverted.ply", "inverted.ply", "inverted"},
      {" --enamel_solid=" + dir_ / "metres.stl" + dentin, "metres.stl", "--scale=1000"},
      {enamel + " --dentin_solid=" + dir_ / "micrometres.stl", "micrometres.stl", "micrometres"},
      {enamel + " --dentin_solid=" + dir_ / "empty.stl", "empty.stl", "empty"},
      {enamel + " --dentin_solid=" + dir_ / "crossing.stl", "crossing.stl", "self-intersecting"},
      {enamel + " --dentin_solid=" + dir_ / "apart.stl", "apart.stl", "share no face"},
      {enamel + " --dentin_solid=" + dir_ / "missing.stl", "missing.stl", "no such file"},
      {enamel + dentin + " --pulp_solid=" + dir_ / "enamel.stl", "enamel.stl",
       "outside the dentin"},
      {enamel + dentin + " --clearance=0", "--clearance=0", "must be > 0"},
      {enamel + dentin + " --tooth_type=wisdom", "--tooth_type=wisdom", "expected incisor"},
      {enamel, "--dentin_solid", "required"},
      {enamel + dentin + " --name=a/b", "--name=a/b", "expected letters"},
      {enamel + dentin + " --into=" + dir_ / "no_scene.json", "no_scene.json", "no_scene.json"},
  };
  for (const Case& c : cases) {
    const std::string out = dir_ / "bad";
    const CommandResult r = RunCommand(kPrepare + c.args + " --out=" + out);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.file), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.problem), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_FALSE(std::filesystem::exists(out)) << c.args;
  }
}

// --outer_scan: an incisor crown of ivory_synth, dentin thrown away, open at the gum line,
// moved and stretched (test_scan.h), through the built binary.
TEST_F(PrepareCliTest, AnOuterScanBecomesAToothTheValidatorAccepts) {
  const test_scan::TestScan scan =
      test_scan::MakeTestScan(ToothType::kCentralIncisor, 0.5, test_scan::KnownTransform());
  const std::string scan_file = dir_ / "crown.stl";
  ASSERT_TRUE(WriteBinaryStl(scan_file, scan.open_scan));
  const std::string out = dir_ / "scan_out";
  const std::string args = " --outer_scan=" + scan_file + " --tooth_type=incisor --out=" + out;
  const CommandResult r = RunCommand(kPrepare + args + " --close_holes --name=21");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("template aligned"), std::string::npos) << r.output;
  Json entry;
  std::string error;
  ASSERT_TRUE(ParseJsonText(Slurp(out + "/tooth.json"), "tooth.json", &entry, &error)) << error;
  Json scene = Json::object();
  scene["format"] = "ivory.scene/1";
  scene["teeth"] = Json::array({entry});
  Scene loaded;
  SceneLoadOptions o;
  o.load_photos = false;
  // The scene loader with the meshes: closed, outward, the dentin and its modes nested.
  ASSERT_TRUE(ParseScene(scene.dump(), "pasted", out, o, &loaded, &error)) << error;
  ASSERT_EQ(loaded.teeth.size(), 1u);
  EXPECT_EQ(loaded.teeth[0].dentin_modes.size(), 3u);
  // The enamel mesh is the scan closed by one fan: one more vertex.
  EXPECT_EQ(loaded.teeth[0].enamel_mesh.num_vertices(), scan.open_scan.num_vertices() + 1);
  Json report;
  ASSERT_TRUE(ParseJsonText(Slurp(out + "/prepare_report.json"), "report", &report, &error));
  const Json& alignment = report["outer_scan"]["alignment"];
  EXPECT_LT(alignment["rms_mm"].get<double>(), 0.03);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(alignment["scale_mesiodistal_axial_labiolingual"][k].get<double>(),
                test_scan::KnownTransform().scale[k], 0.02)
        << k;
  }
  EXPECT_EQ(report["outer_scan"]["openings_closed"], 1);

  // Without --close_holes: exit 2 naming the file, the open edges and the flag; nothing written.
  const std::string refused = dir_ / "refused";
  const std::string open_count = std::to_string(CountBadEdges(scan.open_scan).open);
  const CommandResult c = RunCommand(kPrepare + " --outer_scan=" + scan_file +
                                     " --tooth_type=incisor --out=" + refused);
  EXPECT_EQ(c.status, 2) << c.output;
  EXPECT_NE(c.output.find(scan_file), std::string::npos) << c.output;
  EXPECT_NE(c.output.find("not closed: " + open_count + " open edges"), std::string::npos)
      << c.output;
  EXPECT_NE(c.output.find("--close_holes"), std::string::npos) << c.output;
  EXPECT_FALSE(std::filesystem::exists(refused));

  // Both inputs, neither, or no --tooth_type: exit 2 saying so.
  struct Case {
    std::string args, problem;
  } cases[] = {
      {" --outer_scan=" + scan_file + " --close_holes --tooth_type=incisor" + Solids(),
       "mutually exclusive"},
      {" --outer_scan=" + scan_file +
           " --close_holes --tooth_type=incisor --enamel_solid=" + dir_ / "enamel.stl",
       "mutually exclusive"},
      {"", "no input"},
      {" --outer_scan=" + scan_file + " --close_holes", "needs --tooth_type"},
      {" --outer_scan=" + scan_file + " --close_holes --tooth_type=wisdom", "expected incisor"},
  };
  for (const Case& k : cases) {
    const std::string bad = dir_ / "bad";
    const CommandResult b = RunCommand(kPrepare + k.args + " --out=" + bad);
    EXPECT_EQ(b.status, 2) << k.args << "\n" << b.output;
    EXPECT_NE(b.output.find(k.problem), std::string::npos) << k.args << "\n" << b.output;
    EXPECT_FALSE(std::filesystem::exists(bad)) << k.args;
  }
}

// Photos and light calibration (issue 18): a photo prepared through the binary, and each bad
// input exits 2 naming the file and the value, writing nothing.
TEST_F(PrepareCliTest, PhotosAndLightsBadInputExitsTwoWritingNothing) {
  std::string error;
  Image photo(8, 6, 3), small(4, 4, 3);
  for (float& v : photo.pixels) v = 0.25f;
  ASSERT_TRUE(WriteExr(dir_ / "photo.exr", photo, &error)) << error;
  ASSERT_TRUE(WriteExr(dir_ / "small.exr", small, &error)) << error;
  std::ofstream(dir_ / "not_an_image.png") << "hello";
  std::ofstream(dir_ / "three.csv") << "a,0.1,0.2,0.3,0.1,0.2,0.3\nb,0.3,0.2,0.1,0.3,0.2,0.1\n"
                                       "c,0.5,0.5,0.1,0.5,0.5,0.1\n";
  std::ofstream(dir_ / "lights.csv") << "name,x,y,z,photo\nL00,0,,100,photo.exr\n";
  Json cameras = Json::object();
  cameras["cameras"] = Json::array({Json::object(
      {{"name", "c"},
       {"width", 8},
       {"height", 6},
       {"fx", 10.0},
       {"fy", 10.0},
       {"cx", 4.0},
       {"cy", 3.0},
       {"world_to_camera", Json::array({Json::array({1, 0, 0, 0}), Json::array({0, 1, 0, 0}),
                                        Json::array({0, 0, 1, 50})})}})});
  ASSERT_TRUE(WriteFileAtomic(dir_ / "cameras.json", cameras.dump(), &error)) << error;

  // A good run: the linear EXR and the valid mask beside... here in --out.
  const std::string good = dir_ / "good";
  const CommandResult ok = RunCommand(kPrepare + " --photos=" + dir_ / "photo.exr" +
                                      " --black_frame=" + dir_ / "photo.exr" + " --out=" + good);
  ASSERT_EQ(ok.status, 0) << ok.output;
  Image prepared;
  ASSERT_TRUE(ReadImage(good + "/photo_linear.exr", &prepared, &error)) << error;
  EXPECT_EQ(prepared.pixels[0], 0.f);  // the photo minus itself
  EXPECT_TRUE(std::filesystem::exists(good + "/photo_valid.png"));

  // --highlights: a yellow photo with a white blob at (2, 2) and the user's mask off at (7, 5).
  Image glossy(8, 6, 3), user(8, 6, 1);
  for (int y = 0; y < 6; ++y) {
    for (int x = 0; x < 8; ++x) {
      const float shade = 0.2f + 0.02f * x, spec = (x == 2 && y == 2) ? 0.5f : 0.f;
      glossy.at(x, y, 0) = 0.8f * shade + spec;
      glossy.at(x, y, 1) = 0.6f * shade + spec;
      glossy.at(x, y, 2) = 0.3f * shade + spec;
      user.at(x, y, 0) = x == 7 && y == 5 ? 0.f : 1.f;
    }
  }
  ASSERT_TRUE(WriteExr(dir_ / "glossy.exr", glossy, &error)) << error;
  ASSERT_TRUE(WriteMaskPng(dir_ / "user.png", user, &error)) << error;
  const CommandResult hl = RunCommand(kPrepare + " --photos=" + dir_ / "glossy.exr" +
                                      " --highlights --masks=" + dir_ / "user.png" +
                                      " --highlight_smoothing=0 --out=" + good);
  ASSERT_EQ(hl.status, 0) << hl.output;
  EXPECT_NE(hl.output.find("1 highlight pixels of 47 valid"), std::string::npos) << hl.output;
  Image mask;
  ASSERT_TRUE(ReadImageRaw(good + "/glossy_mask.png", &mask, &error)) << error;
  EXPECT_EQ(mask.at(2, 2, 0), 0.f);  // the highlight
  EXPECT_EQ(mask.at(7, 5, 0), 0.f);  // the user's mask
  EXPECT_EQ(mask.at(3, 2, 0), 1.f);
  EXPECT_TRUE(std::filesystem::exists(good + "/glossy_highlights.png"));

  const std::string lights =
      " --reference_sphere=0,0,0,10 --reference_albedo=0.5,0.5,0.5 "
      "--cameras=" +
      dir_ / "cameras.json";
  struct Case {
    std::string args, file, problem;
  } cases[] = {
      {" --photos=" + dir_ / "photo.exr" + " --black_frame=" + dir_ / "small.exr", "small.exr",
       "the black frame is 4x4 but"},
      {" --photos=" + dir_ / "photo.exr" + " --color_chart=" + dir_ / "three.csv", "three.csv",
       "3 colour-chart patch(es); a 3x3 colour matrix needs at least 4"},
      {" --photos=" + dir_ / "not_an_image.png", "not_an_image.png", "cannot read image"},
      {" --photos=" + dir_ / "photo.exr" + " --saturation=1.5", "--saturation", "(0, 1]"},
      {" --photos=" + dir_ / "photo.exr" + " --highlights --masks=" + dir_ / "small.exr",
       "small.exr", "the mask is 4x4 but"},
      {" --photos=" + dir_ / "photo.exr" + " --highlights --highlight_window=-1",
       "--highlight_window=-1", "or 0 (from the mask)"},
      {" --light_positions=" + dir_ / "lights.csv" + lights, "lights.csv", "line 2: y is missing"},
      {" --light_positions=" + dir_ / "lights.csv" + lights +
           " --reference_mask=" + dir_ / "small.exr",
       "small.exr", "the mask is 4x4 but camera c is 8x6"},
      {" --light_positions=" + dir_ / "lights.csv" + lights + " --camera=nope", "cameras.json",
       "no camera named \"nope\""},
      {" --light_positions=" + dir_ / "lights.csv" +
           " --reference_sphere=0,0,0 --reference_albedo=0.5,0.5,0.5",
       "--reference_sphere=0,0,0", "expected 4"},
  };
  for (const Case& c : cases) {
    const std::string out = dir_ / "bad";
    const CommandResult r = RunCommand(kPrepare + c.args + " --out=" + out);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.file), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.problem), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_FALSE(std::filesystem::exists(out)) << c.args;
  }
  // Beside the originals (no --out): nothing written there either.
  const CommandResult beside = RunCommand(kPrepare + " --photos=" + dir_ / "photo.exr" +
                                          " --black_frame=" + dir_ / "small.exr");
  EXPECT_EQ(beside.status, 2) << beside.output;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "photo_linear.exr"));
}

// --light_positions end to end: a photo of a Lambertian plane written from the formula (pixel
// centres, L = albedo/pi I cos / r^2), its light's intensity back in lights.json, which a scene
// accepts.
TEST_F(PrepareCliTest, LightIntensitiesFromAReferencePlane) {
  const int w = 16, h = 12;
  const double f = 20, albedo = 0.5;
  const Eigen::Vector3d light(10, 5, -80), intensity(2e4, 3e4, 4e4);
  Image photo(w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      // Camera at (0, 0, -50) looking along +z; the plane z = 0.
      const Eigen::Vector3d d((x + 0.5 - w / 2.0) / f, (y + 0.5 - h / 2.0) / f, 1.0);
      const Eigen::Vector3d hit = Eigen::Vector3d(0, 0, -50) + 50 * d;
      const Eigen::Vector3d to_light = light - hit;
      const double r2 = to_light.squaredNorm(), cos = -to_light.z() / std::sqrt(r2);
      for (int c = 0; c < 3; ++c) {
        photo.at(x, y, c) = static_cast<float>(albedo / M_PI * intensity[c] * cos / r2);
      }
    }
  }
  std::string error;
  ASSERT_TRUE(MakeDirectories(dir_ / "ref", &error));
  ASSERT_TRUE(WriteExr(dir_ / "ref/L07.exr", photo, &error)) << error;
  std::ofstream(dir_ / "lights.csv") << "name,x,y,z,photo\nL07,10,5,-80,ref/L07.exr\n";
  Json cameras = Json::parse(R"({"cameras": [{"name": "c", "width": 16, "height": 12,
      "fx": 20.0, "fy": 20.0, "cx": 8.0, "cy": 6.0,
      "world_to_camera": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 50]]}]})");
  ASSERT_TRUE(WriteFileAtomic(dir_ / "cameras.json", cameras.dump(), &error)) << error;
  const std::string out = dir_ / "lights_out";
  const CommandResult r = RunCommand(kPrepare + " --light_positions=" + dir_ / "lights.csv" +
                                     " --reference_plane=0,0,0,0,0,-1 --reference_albedo=0.5,0.5,"
                                     "0.5 --cameras=" +
                                     dir_ / "cameras.json" + " --out=" + out);
  ASSERT_EQ(r.status, 0) << r.output;
  Json lights;
  ASSERT_TRUE(ParseJsonText(Slurp(out + "/lights.json"), "lights.json", &lights, &error)) << error;
  ASSERT_EQ(lights["lights"].size(), 1u);
  EXPECT_EQ(lights["lights"][0]["name"], "L07");
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(lights["lights"][0]["intensity"][c].get<double>() / intensity[c], 1.0, 1e-3) << c;
    EXPECT_EQ(lights["lights"][0]["position"][c].get<double>(), light[c]);
  }
  Json scene = Json::object();
  scene["format"] = "ivory.scene/1";
  scene["cameras"] = cameras["cameras"];
  scene["lights"] = lights["lights"];
  Scene loaded;
  SceneLoadOptions o;
  o.load_meshes = o.load_photos = false;
  EXPECT_TRUE(ParseScene(scene.dump(), "pasted", out, o, &loaded, &error)) << error;
}

}  // namespace
}  // namespace ivory
