// Calibrated cameras in (issue 18, part 1): OpenCV FileStorage calibration files (YAML, XML,
// JSON, as calibrateCamera / stereoCalibrate users write them) and COLMAP text models
// (cameras.txt + images.txt) become ivory cameras (scene-format.md's camera layout), with their
// lens distortion kept beside them for the photo undistortion (prepare/undistort.h).
//
// Pixel centres: ivory's pixel (i, j) covers [i, i+1) x [j, j+1) (ARCHITECTURE.md §2), so the
// centre of the upper-left pixel is (0.5, 0.5), as in COLMAP; OpenCV puts it at (0, 0). An
// OpenCV principal point therefore gains +0.5 in x and y; a COLMAP one is taken as is.
#ifndef IVORY_PREPARE_CAMERA_IMPORT_H_
#define IVORY_PREPARE_CAMERA_IMPORT_H_

#include <array>
#include <string>
#include <vector>

#include "data/json_reader.h"
#include "data/scene.h"

namespace ivory {

// OpenCV's distortion model (calib3d's documentation) in its coefficient order, padded with
// zeros: k1 k2 p1 p2 k3 k4 k5 k6 s1 s2 s3 s4. Of normalised coordinates (x', y') = (x/z, y/z),
// r^2 = x'^2 + y'^2:
//   x'' = x' (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6)
//         + 2 p1 x'y' + p2 (r^2 + 2 x'^2) + s1 r^2 + s2 r^4,
//   y'' = y' (same radial factor) + p1 (r^2 + 2 y'^2) + 2 p2 x'y' + s3 r^2 + s4 r^4.
// COLMAP's SIMPLE_RADIAL, RADIAL, OPENCV and FULL_OPENCV are special cases of it.
struct LensDistortion {
  static constexpr int kCount = 12;
  std::array<double, kCount> coefficients{};

  bool IsZero() const;
  // (x', y') -> (x'', y'').
  void Distort(double x, double y, double* xd, double* yd) const;
};

// A camera as imported: ivory's pinhole (its K in ivory's pixel convention) and the distortion
// of the lens whose photos it describes.
struct CalibratedCamera {
  Camera camera;
  LensDistortion distortion;
  std::string source;  // file (and key) it came from, for messages
};

struct CameraImportOptions {
  // Multiplies every translation: the calibration's length unit in millimetres (1000 for
  // metres, 25.4 for inches; a COLMAP model is up to scale and gets the scale the user knows).
  double scale_to_mm = 1.0;
  // Largest |R R^T - I| accepted (the scene loader's tolerance, data/scene.cc).
  double orthonormal_tolerance = 1e-6;
  // Largest | |q| - 1 | of a COLMAP quaternion (relative to 1 = absolute; COLMAP writes 17
  // significant digits, so a unit quaternion is unit to ~1e-16).
  double quaternion_tolerance = 1e-6;
  // OpenCV: >= 0 takes the extrinsics from row N of `extrinsic_parameters` (the N x 6 rvec |
  // tvec per calibration view that OpenCV's calibration samples write), so the calibration
  // board of view N is the world; -1 reads rvec/R and tvec/T.
  int opencv_view = -1;
};

// One camera from an OpenCV FileStorage file (.yml/.yaml/.xml/.json, optionally .gz). Keys
// read: camera_matrix | cameraMatrix | K | M (3x3, no skew); distortion_coefficients |
// dist_coeffs | distCoeffs | D (4, 5, 8, 12 or 14 numbers, the last two tilt terms zero; absent
// = none); rvec (Rodrigues, 3 numbers) or R (3x3) or neither (identity); tvec | T (3 numbers;
// absent = zero), or row options.opencv_view of extrinsic_parameters; image_width + image_height or
// image_size | imageSize ([w, h]). A nonzero fisheye_model (the calibration tutorial's flag) is
// rejected: cv::fisheye's model differs. `name` is the ivory camera's name.
bool ReadOpenCvCalibration(const std::string& path, const std::string& name,
                           const CameraImportOptions& options, CalibratedCamera* out,
                           std::string* error);

// Every image of a COLMAP text model: DIR/cameras.txt (SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL,
// RADIAL, OPENCV, FULL_OPENCV) and DIR/images.txt (IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID
// NAME, world to camera, each followed by its 2-D points' line, skipped). One camera per image,
// named after the image file without folder and extension; in images.txt's order.
bool ReadColmapModel(const std::string& dir, const CameraImportOptions& options,
                     std::vector<CalibratedCamera>* out, std::string* error);

// {"cameras": [CAMERA, ...]} in scene-format.md's layout (the scene writer's own code), checked
// by the scene parser (names unique, R orthonormal, fx, fy > 0).
bool CamerasJson(const std::vector<CalibratedCamera>& cameras, const std::string& source,
                 std::string* text, std::string* error);

// The distortion sidecar beside cameras.json: {"format": "ivory.distortion/1", "cameras":
// [{"name", "width", "height", "fx", "fy", "cx", "cy", "model": "opencv", "coefficients":
// [12 numbers]}]}, one entry per camera with distortion (the intrinsics in ivory's pixel
// convention, repeated so the undistortion can check it is paired with the right cameras.json).
std::string DistortionJson(const std::vector<CalibratedCamera>& cameras);

// Reads DIR/cameras.json and DIR/distortion.json (absent: no camera has distortion) back.
bool ReadCalibrationDir(const std::string& dir, std::vector<CalibratedCamera>* out,
                        std::string* error);

}  // namespace ivory

#endif  // IVORY_PREPARE_CAMERA_IMPORT_H_
