// Light intensities from photos of a diffuse reference (issue 18, part 4): a sphere or a plane of
// known Lambertian albedo (the paper's Spectralon) at a known place in the scene's mm frame, seen
// by a calibrated camera, one photo per light; light positions from a CSV.
//
// The model is ivory's own (ARCHITECTURE.md §2, render/volume_path_tracer.cc's diffuse vertex):
// a point light of radiant intensity I at distance r, incident at cosθ to the normal, gives
// irradiance I cosθ / r², and a Lambertian surface of albedo ρ reflects the radiance
//   L = ρ/π · I cosθ / r²          (per channel, in air, unshadowed);
// a pixel's value is the mean of L over the pixel's footprint (§2: box-filtered mean radiance).
// So each pixel p predicts C_p = I g_p with the known factor g_p = mean over the footprint of
// ρ cosθ / (π r²), and the estimate is the least-squares I = Σ C_p g_p / Σ g_p² over the valid
// pixels, per channel.
#ifndef IVORY_PREPARE_LIGHT_CALIBRATION_H_
#define IVORY_PREPARE_LIGHT_CALIBRATION_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "data/image.h"
#include "data/scene.h"

namespace ivory {

// The diffuse reference's geometry in the scene's frame (mm).
struct ReferenceGeometry {
  enum Kind { kSphere, kPlane } kind = kSphere;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // sphere
  double radius = 0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // plane
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();

  // Nearest hit t > 0 of o + t d (d unit) and the unit normal there, facing the ray.
  bool Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double* t,
                 Eigen::Vector3d* n) const;
};

struct LightCalibrationOptions {
  int subpixels = 4;  // n x n rays per pixel average g over its footprint
  // Pixels where any footprint ray meets the reference with cosθ below this are left out: near
  // the terminator the prediction is most sensitive to the reference's exact shape and place.
  double min_cos = 0.2;
  // Pixels at or above this linear value in any channel are left out (clipped).
  double max_value = 1e30;
};

struct LightEstimate {
  Rgb intensity = Rgb::Zero();
  int pixels = 0;           // used
  double relative_rms = 0;  // RMS of C - I g over the pixels and channels / mean C
};

// Estimates one light's intensity from `photo` (linear RGB at the camera's size) of the
// reference with albedo `albedo`. `mask`: valid where its first channel is nonzero, or nullptr.
// False with an error when the sizes disagree or no pixel is usable.
bool EstimateLightIntensity(const Camera& camera, const ReferenceGeometry& reference,
                            const Rgb& albedo, const Eigen::Vector3d& light_position,
                            const Image& photo, const Image* mask,
                            const LightCalibrationOptions& options, LightEstimate* estimate,
                            std::string* error);

// One row of the light CSV: `name,x,y,z,photo` (mm, the photo of the reference under that light,
// relative to the CSV's folder). A first line whose x is not a number is a header; blank lines
// and '#' lines are skipped.
struct LightRow {
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  std::string photo;  // resolved against the CSV's folder
  int line = 0;
};

// Errors name the file, the line, the column and the value.
bool ReadLightCsv(const std::string& path, std::vector<LightRow>* rows, std::string* error);

}  // namespace ivory

#endif  // IVORY_PREPARE_LIGHT_CALIBRATION_H_
