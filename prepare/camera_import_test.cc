// Cameras imported from OpenCV FileStorage files and COLMAP text models project known 3-D points
// where each tool's documented model does (written out here independently of the importer):
// OpenCV's calib3d model with its integer pixel centres, COLMAP's camera models with pixel
// centres at +0.5 (ivory's convention, ARCHITECTURE.md §2).
#include "prepare/camera_import.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/core.hpp>

#include "prepare/undistort.h"
#include "render/pinhole_camera.h"
#include "tests/test_util.h"

namespace ivory {
namespace {

// Rodrigues' formula, as cv::Rodrigues documents it: R = cos(t) I + (1 - cos(t)) k k^T +
// sin(t) [k]x, t = |r|, k = r / t.
Eigen::Matrix3d RodriguesFormula(const Eigen::Vector3d& r) {
  const double t = r.norm();
  const Eigen::Vector3d k = r / t;
  Eigen::Matrix3d kx;
  kx << 0, -k.z(), k.y(), k.z(), 0, -k.x(), -k.y(), k.x(), 0;
  return std::cos(t) * Eigen::Matrix3d::Identity() + (1 - std::cos(t)) * k * k.transpose() +
         std::sin(t) * kx;
}

// OpenCV's projectPoints with k1 k2 p1 p2 k3: pixel coordinates with integer pixel centres.
Eigen::Vector2d OpenCvProject(const Eigen::Matrix3d& k, const double d[5], const Eigen::Matrix3d& r,
                              const Eigen::Vector3d& t, const Eigen::Vector3d& world) {
  const Eigen::Vector3d c = r * world + t;
  const double x = c.x() / c.z(), y = c.y() / c.z();
  const double r2 = x * x + y * y;
  const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
  const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
  const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
  return Eigen::Vector2d(k(0, 0) * xd + k(0, 2), k(1, 1) * yd + k(1, 2));
}

// Where ivory puts the point in the *distorted* photo: the imported pinhole's projection, taken
// through the undistortion's source map (identity for a camera without distortion).
Eigen::Vector2d IvoryPhotoPixel(const CalibratedCamera& c, const Eigen::Vector3d& world_mm) {
  Eigen::Vector2d p = Eigen::Vector2d::Constant(std::nan(""));
  EXPECT_TRUE(PinholeCamera(c.camera).Project(world_mm, &p));
  return DistortedSource(c.camera, c.distortion, p.x(), p.y());
}

// Points in front of the camera of the file written below, in the file's unit (metres).
std::vector<Eigen::Vector3d> TestPoints() {
  return {{0, 0, 0}, {0.03, -0.02, 0.01}, {-0.05, 0.04, -0.02}, {0.06, 0.05, 0.03}};
}

class OpenCvFileTest : public ::testing::TestWithParam<const char*> {};

TEST_P(OpenCvFileTest, ProjectsLikeOpenCvsModelWithHalfPixelShift) {
  TempDir dir("camera-import");
  const std::string path = dir / (std::string("left") + GetParam());
  const Eigen::Matrix3d k =
      (Eigen::Matrix3d() << 1210.5, 0, 643.25, 0, 1198.75, 481.5, 0, 0, 1).finished();
  const double d[5] = {-0.21, 0.09, 0.0013, -0.0021, -0.02};
  const Eigen::Vector3d rvec(0.1, -0.25, 0.05), tvec(0.012, -0.034, 0.41);  // metres
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    ASSERT_TRUE(fs.isOpened());
    cv::Mat km(3, 3, CV_64F), dm(1, 5, CV_64F, const_cast<double*>(d)), rm(3, 1, CV_64F),
        tm(3, 1, CV_64F);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) km.at<double>(i, j) = k(i, j);
      rm.at<double>(i) = rvec[i];
      tm.at<double>(i) = tvec[i];
    }
    // The keys of OpenCV's calibration sample (samples/cpp/calibration.cpp) and solvePnP's.
    fs << "image_width" << 1280 << "image_height" << 960 << "camera_matrix" << km
       << "distortion_coefficients" << dm << "rvec" << rm << "tvec" << tm;
  }
  CameraImportOptions o;
  o.scale_to_mm = 1000;
  CalibratedCamera c;
  std::string error;
  ASSERT_TRUE(ReadOpenCvCalibration(path, "left", o, &c, &error)) << error;
  EXPECT_EQ(c.camera.name, "left");
  EXPECT_EQ(c.camera.width, 1280);
  EXPECT_EQ(c.camera.height, 960);
  const Eigen::Matrix3d r = RodriguesFormula(rvec);
  for (const Eigen::Vector3d& x : TestPoints()) {
    const Eigen::Vector2d opencv = OpenCvProject(k, d, r, tvec, x);
    const Eigen::Vector2d ivory = IvoryPhotoPixel(c, 1000 * x);
    // OpenCV's pixel u covers [u - 0.5, u + 0.5), ivory's [u, u + 1).
    EXPECT_NEAR(ivory.x(), opencv.x() + 0.5, 1e-8) << x.transpose();
    EXPECT_NEAR(ivory.y(), opencv.y() + 0.5, 1e-8) << x.transpose();
    EXPECT_EQ(std::floor(ivory.x()), std::round(opencv.x()));
  }
}

INSTANTIATE_TEST_SUITE_P(Formats, OpenCvFileTest, ::testing::Values(".yml", ".xml", ".json"));

TEST(OpenCvFile, StereoCalibrateKeysWithoutDistortion) {
  // stereoCalibrate's second camera: K, D (all zero), R (3x3), T, image_size; a pinhole.
  TempDir dir("camera-import");
  const std::string path = dir / "right.json";
  const Eigen::Matrix3d r = RodriguesFormula(Eigen::Vector3d(0.02, 0.3, -0.01));
  const Eigen::Vector3d t(-62.0, 0.5, 3.0);  // already mm
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    cv::Mat km = (cv::Mat_<double>(3, 3) << 900, 0, 399.5, 0, 900, 299.5, 0, 0, 1);
    cv::Mat rm(3, 3, CV_64F), tm(3, 1, CV_64F);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) rm.at<double>(i, j) = r(i, j);
      tm.at<double>(i) = t[i];
    }
    fs << "image_size" << cv::Size(800, 600) << "K" << km << "D" << cv::Mat::zeros(1, 5, CV_64F)
       << "R" << rm << "T" << tm;
  }
  CalibratedCamera c;
  std::string error;
  ASSERT_TRUE(ReadOpenCvCalibration(path, "right", CameraImportOptions(), &c, &error)) << error;
  EXPECT_TRUE(c.distortion.IsZero());
  EXPECT_EQ(c.camera.width, 800);
  EXPECT_EQ(c.camera.height, 600);
  const double d[5] = {0, 0, 0, 0, 0};
  const Eigen::Matrix3d k = (Eigen::Matrix3d() << 900, 0, 399.5, 0, 900, 299.5, 0, 0, 1).finished();
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(10, 20, 400), Eigen::Vector3d(-30, 5, 350)}) {
    Eigen::Vector2d p;
    ASSERT_TRUE(PinholeCamera(c.camera).Project(x, &p));
    const Eigen::Vector2d opencv = OpenCvProject(k, d, r, t, x);
    EXPECT_NEAR(p.x(), opencv.x() + 0.5, 1e-9);
    EXPECT_NEAR(p.y(), opencv.y() + 0.5, 1e-9);
  }
  // The principal point (399.5, 299.5) is the image centre in OpenCV's convention: ivory's
  // centre of an 800 x 600 image is (400, 300).
  EXPECT_DOUBLE_EQ(c.camera.cx, 400.0);
  EXPECT_DOUBLE_EQ(c.camera.cy, 300.0);
}

TEST(OpenCvFile, ExtrinsicsOfACalibrationView) {
  // calibration.cpp's extrinsic_parameters: one row (rvec, tvec) per view, the board's pose.
  TempDir dir("camera-import");
  const std::string path = dir / "calib.yml";
  const double views[3][6] = {
      {0.1, 0.2, 0.0, 10, 20, 500}, {-0.2, 0.05, 0.3, -15, 5, 450}, {0.0, -0.4, 0.1, 0, -30, 520}};
  const Eigen::Matrix3d k =
      (Eigen::Matrix3d() << 2000, 0, 959.5, 0, 2000, 539.5, 0, 0, 1).finished();
  const double d[5] = {-0.05, 0.1, 0, 0, 0};
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    cv::Mat km(3, 3, CV_64F);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) km.at<double>(i, j) = k(i, j);
    }
    fs << "image_width" << 1920 << "image_height" << 1080 << "camera_matrix" << km
       << "distortion_coefficients" << cv::Mat(5, 1, CV_64F, const_cast<double*>(d))
       << "extrinsic_parameters" << cv::Mat(3, 6, CV_64F, const_cast<double*>(&views[0][0]));
  }
  CameraImportOptions o;
  o.opencv_view = 1;
  CalibratedCamera c;
  std::string error;
  ASSERT_TRUE(ReadOpenCvCalibration(path, "cam", o, &c, &error)) << error;
  const Eigen::Matrix3d r = RodriguesFormula(Eigen::Vector3d(-0.2, 0.05, 0.3));
  const Eigen::Vector3d t(-15, 5, 450);
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(30, -20, 10)}) {
    const Eigen::Vector2d opencv = OpenCvProject(k, d, r, t, x);
    const Eigen::Vector2d ivory = IvoryPhotoPixel(c, x);
    EXPECT_NEAR(ivory.x(), opencv.x() + 0.5, 1e-8);
    EXPECT_NEAR(ivory.y(), opencv.y() + 0.5, 1e-8);
  }
  o.opencv_view = 3;
  EXPECT_FALSE(ReadOpenCvCalibration(path, "cam", o, &c, &error));
  EXPECT_NE(error.find("extrinsic_parameters = 3x6"), std::string::npos) << error;
  EXPECT_NE(error.find("has 3 views, view 3 was asked for"), std::string::npos) << error;
}

// COLMAP's documented camera models (src/colmap/sensor/models.h): normalised (u, v), then
// distortion, then f u + c; pixel centres at +0.5.
struct ColmapCase {
  const char* line;  // cameras.txt line without the id
  Eigen::Vector2d (*project)(double u, double v);
};

Eigen::Vector2d SimplePinhole(double u, double v) { return {1500 * u + 320.5, 1500 * v + 240.25}; }
Eigen::Vector2d Pinhole(double u, double v) { return {1450 * u + 321, 1470 * v + 239}; }
Eigen::Vector2d SimpleRadial(double u, double v) {
  const double r2 = u * u + v * v, f = 1 + 0.12 * r2;
  return {1400 * u * f + 300, 1400 * v * f + 250};
}
Eigen::Vector2d Radial(double u, double v) {
  const double r2 = u * u + v * v, f = 1 - 0.2 * r2 + 0.05 * r2 * r2;
  return {1380 * u * f + 318, 1380 * v * f + 242};
}
Eigen::Vector2d OpenCvModel(double u, double v) {
  const double k1 = -0.15, k2 = 0.03, p1 = 0.002, p2 = -0.001;
  const double r2 = u * u + v * v, radial = k1 * r2 + k2 * r2 * r2;
  const double du = u * radial + 2 * p1 * u * v + p2 * (r2 + 2 * u * u);
  const double dv = v * radial + 2 * p2 * u * v + p1 * (r2 + 2 * v * v);
  return {1420 * (u + du) + 322, 1430 * (v + dv) + 238};
}

TEST(ColmapModel, ProjectsLikeColmapsModelsWithoutShift) {
  const ColmapCase cases[] = {
      {"SIMPLE_PINHOLE 640 480 1500 320.5 240.25", SimplePinhole},
      {"PINHOLE 640 480 1450 1470 321 239", Pinhole},
      {"SIMPLE_RADIAL 640 480 1400 300 250 0.12", SimpleRadial},
      {"RADIAL 640 480 1380 318 242 -0.2 0.05", Radial},
      {"OPENCV 640 480 1420 1430 322 238 -0.15 0.03 0.002 -0.001", OpenCvModel},
  };
  TempDir dir("colmap");
  std::ofstream cameras(dir / "cameras.txt"), images(dir / "images.txt");
  cameras << "# Camera list with one line of data per camera:\n"
             "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n";
  images << "# Image list with two lines of data per image:\n"
            "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
            "#   POINTS2D[] as (X, Y, POINT3D_ID)\n";
  images.precision(17);
  std::vector<Eigen::Matrix3d> rotations;
  std::vector<Eigen::Vector3d> translations;
  for (int i = 0; i < 5; ++i) {
    cameras << i + 1 << " " << cases[i].line << "\n";
    // A unit quaternion (w, x, y, z) and its rotation by the textbook formula.
    Eigen::Vector4d q(1.0, 0.05 * i, -0.03 + 0.02 * i, 0.04);
    q.normalize();
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    Eigen::Matrix3d r;
    r << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
    const Eigen::Vector3d t(0.1 * i, -0.2, 4.0 + i);  // model units
    rotations.push_back(r);
    translations.push_back(t);
    images << 10 + i << " " << w << " " << x << " " << y << " " << z << " " << t.x() << " " << t.y()
           << " " << t.z() << " " << i + 1 << " rig/IMG_" << i << ".JPG\n";
    // The 2-D points line: empty for one image (COLMAP writes it so), else a few points.
    images << (i == 2 ? "" : "12.5 30.25 -1 100.5 200.75 7") << "\n";
  }
  cameras.close();
  images.close();
  CameraImportOptions o;
  o.scale_to_mm = 25.0;
  std::vector<CalibratedCamera> imported;
  std::string error;
  ASSERT_TRUE(ReadColmapModel(dir.path(), o, &imported, &error)) << error;
  ASSERT_EQ(imported.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(imported[i].camera.name, "IMG_" + std::to_string(i));
    EXPECT_EQ(imported[i].camera.width, 640);
    EXPECT_EQ(imported[i].distortion.IsZero(), i < 2) << cases[i].line;
    for (const Eigen::Vector3d& world :
         {Eigen::Vector3d(0.2, 0.1, 0.3), Eigen::Vector3d(-0.4, 0.3, -0.1)}) {
      const Eigen::Vector3d c = rotations[i] * world + translations[i];
      const Eigen::Vector2d colmap = cases[i].project(c.x() / c.z(), c.y() / c.z());
      const Eigen::Vector2d ivory = IvoryPhotoPixel(imported[i], o.scale_to_mm * world);
      EXPECT_NEAR(ivory.x(), colmap.x(), 1e-8) << cases[i].line;
      EXPECT_NEAR(ivory.y(), colmap.y(), 1e-8) << cases[i].line;
    }
  }
}

TEST(ColmapModel, FullOpenCvIsOpenCvsRationalModel) {
  TempDir dir("colmap");
  std::ofstream(dir / "cameras.txt")
      << "1 FULL_OPENCV 100 80 500 510 50 40 -0.1 0.02 0.001 0.002 -0.003 0.04 0.01 -0.002\n";
  std::ofstream(dir / "images.txt") << "1 1 0 0 0 0 0 10 1 a.png\n\n";
  std::vector<CalibratedCamera> imported;
  std::string error;
  ASSERT_TRUE(ReadColmapModel(dir.path(), CameraImportOptions(), &imported, &error)) << error;
  ASSERT_EQ(imported.size(), 1u);
  // COLMAP's FullOpenCVCameraModel: radial = (1 + k1 r2 + k2 r4 + k3 r6) / (1 + k4 r2 + k5 r4 +
  // k6 r6), tangential as OPENCV.
  const double u = 0.3, v = -0.2, r2 = u * u + v * v;
  const double radial = (1 - 0.1 * r2 + 0.02 * r2 * r2 - 0.003 * r2 * r2 * r2) /
                        (1 + 0.04 * r2 + 0.01 * r2 * r2 - 0.002 * r2 * r2 * r2);
  const double ud = u * radial + 2 * 0.001 * u * v + 0.002 * (r2 + 2 * u * u);
  const double vd = v * radial + 2 * 0.002 * u * v + 0.001 * (r2 + 2 * v * v);
  const Eigen::Vector2d p =
      DistortedSource(imported[0].camera, imported[0].distortion, 500 * u + 50, 510 * v + 40);
  EXPECT_NEAR(p.x(), 500 * ud + 50, 1e-9);
  EXPECT_NEAR(p.y(), 510 * vd + 40, 1e-9);
}

TEST(CalibrationDir, DistortionSidecarRoundTripsAndMustMatchTheCameras) {
  TempDir dir("calibration-dir");
  CalibratedCamera a, b;
  a.camera.name = "a";
  a.camera.width = 64;
  a.camera.height = 48;
  a.camera.fx = a.camera.fy = 100;
  a.camera.cx = 32;
  a.camera.cy = 24;
  a.distortion.coefficients = {-0.1, 0.02, 0.001, 0, 0.003, 0, 0, 0, 0, 0, 0, 0.0004};
  b = a;
  b.camera.name = "b";
  b.distortion = LensDistortion();
  std::string text, error;
  ASSERT_TRUE(CamerasJson({a, b}, "test", &text, &error)) << error;
  std::ofstream(dir / "cameras.json") << text;
  std::ofstream(dir / "distortion.json") << DistortionJson({a, b});
  std::vector<CalibratedCamera> read;
  ASSERT_TRUE(ReadCalibrationDir(dir.path(), &read, &error)) << error;
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[0].distortion.coefficients, a.distortion.coefficients);
  EXPECT_TRUE(read[1].distortion.IsZero());
  // A sidecar of another calibration (fx differs) is refused, naming the key and the value.
  CalibratedCamera other = a;
  other.camera.fx = 101;
  std::ofstream(dir / "distortion.json") << DistortionJson({other});
  ASSERT_FALSE(ReadCalibrationDir(dir.path(), &read, &error));
  EXPECT_NE(error.find("cameras[0].fx = 101"), std::string::npos) << error;
}

}  // namespace
}  // namespace ivory
