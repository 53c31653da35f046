// ivory_prepare's camera path on the command line: an OpenCV calibration and a COLMAP model
// become a cameras.json the scene loader accepts, photos are undistorted beside it, and each
// bad input exits 2 naming the file, the key and the value, with nothing written.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "data/image.h"
#include "data/json_reader.h"
#include "data/scene.h"
#include "tests/test_util.h"

namespace ivory {
namespace {

const std::string kPrepare = std::string(IVORY_BINARY_DIR) + "/prepare/ivory_prepare";

std::string Matrix(const char* name, int rows, int cols, const std::string& data) {
  return std::string(name) + ": !!opencv-matrix\n   rows: " + std::to_string(rows) +
         "\n   cols: " + std::to_string(cols) + "\n   dt: d\n   data: [ " + data + " ]\n";
}

// A calibration file as OpenCV writes it, with one part replaceable.
struct Calibration {
  std::string size = "image_width: 64\nimage_height: 48\n";
  std::string k = Matrix("camera_matrix", 3, 3, "80., 0., 31.5, 0., 82., 23.5, 0., 0., 1.");
  std::string d = Matrix("distortion_coefficients", 5, 1, "0.1, -0.02, 0.001, 0.002, 0.");
  std::string r = Matrix("rvec", 3, 1, "0.05, -0.1, 0.02");
  std::string t = Matrix("tvec", 3, 1, "0.01, 0.02, 0.2");
  std::string Text() const { return "%YAML:1.0\n---\n" + size + k + d + r + t; }
};

class CameraCliTest : public ::testing::Test {
 protected:
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = dir_ / name;
    std::filesystem::create_directories(std::filesystem::path(path).parent_path());
    std::ofstream(path) << text;
    return path;
  }
  // Runs ivory_prepare with `args` and --out=DIR/out; expects exit 2, every string of `expect`
  // in the message, and no output folder.
  void ExpectBadInput(const std::string& args, std::initializer_list<std::string> expect) {
    const std::string out = dir_ / "out";
    const CommandResult r = RunCommand(kPrepare + " " + args + " --out=" + out);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    for (const std::string& e : expect) {
      EXPECT_NE(r.output.find(e), std::string::npos) << "missing \"" << e << "\" in\n" << r.output;
    }
    EXPECT_FALSE(std::filesystem::exists(out)) << args;
  }
  std::string Colmap(const std::string& cameras, const std::string& images) {
    Write("colmap/cameras.txt", cameras);
    Write("colmap/images.txt", images);
    return dir_ / "colmap";
  }
  TempDir dir_{"camera-cli"};
};

TEST_F(CameraCliTest, OpenCvCalibrationAndUndistortedPhotos) {
  const std::string cal = Write("left.yml", Calibration().Text());
  Image photo(64, 48, 3);
  for (size_t i = 0; i < photo.pixels.size(); ++i) photo.pixels[i] = 0.25f;
  std::string error;
  ASSERT_TRUE(WriteExr(dir_ / "left_L00.exr", photo, &error)) << error;
  const std::string out = dir_ / "out";
  const CommandResult r =
      RunCommand(kPrepare + " --opencv_calibration=" + cal +
                 " --scale_to_mm=1000 --undistort_photos=" + dir_ / "left_*.exr" + " --out=" + out);
  ASSERT_EQ(r.status, 0) << r.output;
  // cameras.json is {"cameras": [...]}, pasted into a scene it loads.
  Json cameras;
  ASSERT_TRUE(ParseJsonText(Slurp(out + "/cameras.json"), "cameras.json", &cameras, &error));
  ASSERT_EQ(cameras.size(), 1u);
  Json scene = Json::object();
  scene["format"] = "ivory.scene/1";
  scene["cameras"] = cameras["cameras"];
  Scene loaded;
  SceneLoadOptions o;
  o.load_photos = false;
  ASSERT_TRUE(ParseScene(scene.dump(), "pasted", out, o, &loaded, &error)) << error;
  ASSERT_EQ(loaded.cameras.size(), 1u);
  EXPECT_EQ(loaded.cameras[0].name, "left");
  EXPECT_DOUBLE_EQ(loaded.cameras[0].cx, 32.0);                       // 31.5 + 0.5
  EXPECT_NEAR(loaded.cameras[0].world_to_camera(2, 3), 200.0, 1e-9);  // 0.2 m
  // The undistorted photo and its valid-pixel mask (the corners see beyond the sensor).
  Image undistorted, valid;
  ASSERT_TRUE(ReadImage(out + "/undistorted/left_L00.exr", &undistorted, &error)) << error;
  ASSERT_TRUE(ReadImageRaw(out + "/undistorted/left_L00_valid.png", &valid, &error)) << error;
  EXPECT_EQ(undistorted.width, 64);
  EXPECT_EQ(valid.height, 48);
  EXPECT_EQ(valid.at(0, 0, 0), 0.f);
  EXPECT_EQ(valid.at(32, 24, 0), 1.f);
  EXPECT_NEAR(undistorted.at(32, 24, 1), 0.25f, 1e-6);
  EXPECT_NE(r.output.find("outside the photo"), std::string::npos) << r.output;

  // A later run undistorts with the calibration written above (--calibration_dir).
  const std::string out2 = dir_ / "out2";
  const CommandResult again = RunCommand(kPrepare + " --calibration_dir=" + out +
                                         " --undistort_photos=" + dir_ / "left_L00.exr" +
                                         " --photo_camera=left --out=" + out2);
  ASSERT_EQ(again.status, 0) << again.output;
  Image second;
  ASSERT_TRUE(ReadImage(out2 + "/undistorted/left_L00.exr", &second, &error)) << error;
  EXPECT_EQ(second.pixels, undistorted.pixels);
}

TEST_F(CameraCliTest, ColmapModelOneCameraPerImage) {
  const std::string model = Colmap(
      "# CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n1 PINHOLE 64 48 70 71 32 24\n"
      "2 SIMPLE_PINHOLE 32 24 40 16 12\n",
      "# IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
      "1 1 0 0 0 0.5 0 2 1 top.jpg\n1.0 2.0 -1\n"
      "2 0.70710678118654752 0 0.70710678118654752 0 0 0 3 2 side/cam_b.png\n\n");
  const std::string out = dir_ / "out";
  const CommandResult r =
      RunCommand(kPrepare + " --colmap_model=" + model + " --scale_to_mm=10 --out=" + out);
  ASSERT_EQ(r.status, 0) << r.output;
  Json cameras;
  std::string error;
  ASSERT_TRUE(ParseJsonText(Slurp(out + "/cameras.json"), "cameras.json", &cameras, &error));
  ASSERT_EQ(cameras["cameras"].size(), 2u);
  EXPECT_EQ(cameras["cameras"][0]["name"], "top");
  EXPECT_EQ(cameras["cameras"][1]["name"], "cam_b");
  EXPECT_EQ(cameras["cameras"][0]["cx"], 32.0);  // COLMAP's pixel centres are ivory's
  EXPECT_NEAR(cameras["cameras"][0]["world_to_camera"][0][3].get<double>(), 5.0, 1e-12);
  EXPECT_NEAR(cameras["cameras"][1]["world_to_camera"][2][3].get<double>(), 30.0, 1e-12);
  // A 90-degree turn about y: the camera's z axis is the world's -x... row 2 of R = (-1, 0, 0).
  EXPECT_NEAR(cameras["cameras"][1]["world_to_camera"][2][0].get<double>(), -1.0, 1e-12);
  // A photo of a camera without distortion needs nothing.
  Image photo(64, 48, 3);
  ASSERT_TRUE(WriteExr(dir_ / "top.exr", photo, &error)) << error;
  const CommandResult u =
      RunCommand(kPrepare + " --undistort_photos=" + dir_ / "top.exr" + " --out=" + out);
  ASSERT_EQ(u.status, 0) << u.output;
  EXPECT_NE(u.output.find("no lens distortion"), std::string::npos) << u.output;
  EXPECT_FALSE(std::filesystem::exists(out + "/undistorted"));
}

TEST_F(CameraCliTest, BadOpenCvIntrinsics) {
  Calibration c;
  c.k = Matrix("camera_matrix", 2, 3, "80., 0., 31.5, 0., 82., 23.5");
  std::string f = Write("k23.yml", c.Text());
  ExpectBadInput("--opencv_calibration=" + f,
                 {f, "camera_matrix = 2x3 [80, 0, 31.5, 0, 82, 23.5]", "expected a 3x3"});

  c = Calibration();
  c.k = Matrix("camera_matrix", 3, 3, "-80., 0., 31.5, 0., 82., 23.5, 0., 0., 1.");
  f = Write("negative_f.yml", c.Text());
  ExpectBadInput("--opencv_calibration=" + f, {f, "camera_matrix = 3x3 [-80,", "must be > 0"});

  c = Calibration();
  c.k = "";
  f = Write("no_k.yml", c.Text());
  ExpectBadInput("--opencv_calibration=" + f, {f, "camera_matrix: missing"});

  c = Calibration();
  c.size = "";
  f = Write("no_size.yml", c.Text());
  ExpectBadInput("--opencv_calibration=" + f, {f, "image_width: missing"});
}

TEST_F(CameraCliTest, BadOpenCvExtrinsicsDistortionAndFiles) {
  Calibration c;
  std::string f;
  c.r = Matrix("R", 3, 3, "1., 0.01, 0., 0., 1., 0., 0., 0., 1.");
  f = Write("skewed_r.yml", c.Text());
  ExpectBadInput("--opencv_calibration=" + f,
                 {f, "R = 3x3 [1, 0.01, 0,", "not a rotation: max |R R^T - I| = 0.01"});

  c = Calibration();
  c.d = Matrix("distortion_coefficients", 6, 1, "0.1, 0., 0., 0., 0., 0.");
  f = Write("six.yml", c.Text());
  ExpectBadInput("--opencv_calibration=" + f,
                 {f, "distortion_coefficients = 6x1", "expected 4, 5, 8, 12 or 14"});

  f = Write("broken.yml", "%YAML:1.0\n---\ncamera_matrix: [1, 2\n");
  ExpectBadInput("--opencv_calibration=" + f, {f, "cannot parse"});
  ExpectBadInput("--opencv_calibration=" + dir_ / "absent.yml", {"absent.yml: no such file"});
  f = Write("plain.yml", Calibration().Text());
  ExpectBadInput("--opencv_calibration=" + f + " --opencv_view=2",
                 {f, "extrinsic_parameters: missing (view 2 was asked for"});
}

TEST_F(CameraCliTest, NonPositiveScale) {
  const std::string f = Write("ok.yml", Calibration().Text());
  ExpectBadInput("--opencv_calibration=" + f + " --scale_to_mm=0", {"--scale_to_mm=0:"});
  ExpectBadInput("--opencv_calibration=" + f + " --scale_to_mm=-2", {"--scale_to_mm=-2:"});
  // Without an import there is nothing to scale (the cameras read back are in mm).
  ExpectBadInput("--undistort_photos=" + dir_ / "p.exr" + " --scale_to_mm=10",
                 {"--scale_to_mm applies to an import"});
}

TEST_F(CameraCliTest, BadColmapModels) {
  const std::string image = "1 1 0 0 0 0 0 2 1 a.jpg\n\n";
  std::string m = Colmap("1 OPENCV_FISHEYE 64 48 70 70 32 24 0 0 0 0\n", image);
  ExpectBadInput("--colmap_model=" + m,
                 {m + "/cameras.txt line 1", "MODEL = OPENCV_FISHEYE", "not supported"});

  m = Colmap("1 PINHOLE 64 48 0 70 32 24\n", image);
  ExpectBadInput("--colmap_model=" + m, {"cameras.txt line 1", "fx = 0", "must be > 0"});

  m = Colmap("1 PINHOLE 64 48 70 70 32\n", image);
  ExpectBadInput("--colmap_model=" + m, {"cameras.txt line 1", "4 parameters, the line has 3"});

  m = Colmap("# header\n1 PINHOLE 64 48 70 70 32 24\n",
             "# header\n1 0.9 0.1 0 0 0 0 2 1 a.jpg\n\n");
  ExpectBadInput("--colmap_model=" + m,
                 {m + "/images.txt line 2", "QW QX QY QZ = 0.9 0.1 0 0", "not a unit quaternion"});

  m = Colmap("1 PINHOLE 64 48 70 70 32 24\n", "1 1 0 0 0 0 0 2 7 a.jpg\n\n");
  ExpectBadInput("--colmap_model=" + m, {"images.txt line 1", "CAMERA_ID = 7", "no such camera"});

  m = Colmap("1 PINHOLE 64 48 70 70 32 24\n",
             "1 1 0 0 0 0 0 2 1 x/a.jpg\n\n2 1 0 0 0 0 0 3 1 y/a.png\n\n");
  ExpectBadInput("--colmap_model=" + m, {"images.txt line 3", "already the name of image x/a.jpg"});
}

TEST_F(CameraCliTest, PhotoOfAnotherSizeWritesNothing) {
  const std::string cal = Write("left.yml", Calibration().Text());
  Image photo(60, 48, 3);
  std::string error;
  ASSERT_TRUE(WriteExr(dir_ / "left.exr", photo, &error)) << error;
  ExpectBadInput("--opencv_calibration=" + cal + " --undistort_photos=" + dir_ / "left.exr",
                 {dir_ / "left.exr", "image size 60x48 disagrees with the calibration",
                  "camera \"left\"", "width = 64, height = 48"});
  ExpectBadInput("--opencv_calibration=" + cal + " --undistort_photos=" + dir_ / "none_*.exr",
                 {"matches no file"});
  ExpectBadInput("--opencv_calibration=" + cal + " --colmap_model=" + dir_.path(),
                 {"mutually exclusive"});
}

}  // namespace
}  // namespace ivory
