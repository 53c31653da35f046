// A synthetic capture written out as a real rig gives it (issue 18's last paragraph), so the
// preparation path (cameras, photos, assembly) can be run end to end against a known truth.
//
// The camera model, per pixel and channel c of the synthetic linear photo v:
//   x    = exposure * white_balance[c] * v + black          (black: the dark level, linear)
//   code = round(255 * srgb(clamp(x, 0, 1)))                (8-bit sRGB JPEG or PNG)
// with black = srgb^-1(black_level_code / 255), so the black frame (a photo of constant code
// black_level_code) decodes to exactly that level and subtracting it leaves exposure * gain * v
// up to the 8-bit step. The colour chart's patches (the ColorChecker's published sRGB values,
// linearised, as references) are "measured" through the same model: code, decoded, black
// subtracted, i.e. what a chart photo prepared without --color_chart gives.
//
// Written into the output folder:
//   photos/CAMERA_LIGHT.jpg (or .png)      the photos
//   black_frame.jpg                         constant black_level_code, the cameras' size
//   color_chart.csv                         name,measured_rgb,reference_rgb (24 patches)
//   calibration/CAMERA.yml                  OpenCV FileStorage: camera_matrix (cx, cy - 0.5:
//                                           OpenCV's pixel centres), zero distortion_coefficients,
//                                           R, T (world_to_camera), image_width, image_height
//   lights.json                             the synthetic lights (positions and intensities:
//                                           the light calibration from sphere photos is skipped)
//   masks/CAMERA.png                        the user's masks (copied)
//   meshes/*, tooth.json, backdrop.json     the teeth (as the tooth import writes them) and the
//                                           gums and diffuse objects, at their start parameters
//   truth.json                              the ground truth, its paths valid in this folder
#ifndef IVORY_PREPARE_REAL_CAPTURE_WRITER_H_
#define IVORY_PREPARE_REAL_CAPTURE_WRITER_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "data/scene.h"

namespace ivory {

struct RealCaptureOptions {
  double exposure = 0.8;  // the exposure error (a multiplier of the linear signal)
  Eigen::Vector3d white_balance = Eigen::Vector3d(1.12, 1.0, 0.86);  // per-channel gains
  int black_level_code = 3;                                          // 8-bit code of the dark level
  std::string format = "jpg";  // "jpg" (quality 100, no chroma subsampling) or "png"
  int jpeg_quality = 100;
};

struct RealCaptureReport {
  int photos = 0;
  int clipped_values = 0;  // pixel-channels at code 255
  double black_level = 0;  // linear
  std::vector<std::string> calibration_files;
};

// The model's code of linear value v in channel c (exposed for tests and the chart).
int CameraCode(double v, int channel, const RealCaptureOptions& options);

// The 24 ColorChecker patches: names and reference linear sRGB.
void ColorCheckerReference(std::vector<std::string>* names, std::vector<Eigen::Vector3d>* linear);

// Reads `synth_scene` (an ivory_synth scene.json with its photos; truth.json beside it is
// optional) and writes the capture into `out_dir`. Errors name the file.
bool WriteRealCapture(const std::string& synth_scene, const std::string& out_dir,
                      const RealCaptureOptions& options, RealCaptureReport* report,
                      std::string* error);

// How close prepared linear photos are to the synthetic ones, per camera:light pair of
// `prepared_scene` (matched in `synth_scene`): sqrt(Σ (p - s)^2 / Σ s^2) over the pixels valid in
// both scenes' masks, all channels. With `model`, also the floor the 8-bit codes alone set:
// the same measure of (Decode(CameraCode(s)) - black) / (exposure gain) against s, i.e. a
// lossless (PNG) photo prepared with the exact inverse of the exposure and white balance.
struct PhotoAgreement {
  std::string camera, light;
  double relative_rms = 0;
  double quantisation_floor = 0;
  long valid_pixels = 0;
};
bool ComparePreparedPhotos(const std::string& synth_scene, const std::string& prepared_scene,
                           const RealCaptureOptions* model, std::vector<PhotoAgreement>* per_photo,
                           double* overall, double* overall_floor, std::string* error);

}  // namespace ivory

#endif  // IVORY_PREPARE_REAL_CAPTURE_WRITER_H_
