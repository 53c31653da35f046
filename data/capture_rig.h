// The camera and light rig of the synthetic captures, after the paper's setup (Velinov et al.
// 2018 §5.1): a few cameras on a horizontal arc in front of the mouth and many point lights on
// the frontal hemisphere. World frame as in synthetic_capture.h (y up, z toward the cameras).
#ifndef IVORY_DATA_CAPTURE_RIG_H_
#define IVORY_DATA_CAPTURE_RIG_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "data/scene.h"

namespace ivory {

struct RigOptions {
  int cameras = 3;  // 1: "center"; 2: + "left"; 3: + "right"
  int width = 128;
  int height = 96;
  double camera_distance = 280.0;  // mm from the target
  double side_angle_deg = 27.5;    // the side cameras' azimuth about the vertical axis
  double fill = 0.85;              // the fitted points span this fraction of the frame
  int lights = 54;
  // Lights on the whole sphere (transillumination: lights behind the teeth too) instead of the
  // frontal hemisphere. Their order then alternates between the hemispheres, so that any
  // leading subset of L00, L01, ... lights the teeth from both sides.
  bool full_sphere = false;
  double light_distance = 1000.0;  // mm from the target
  // Radiant intensity per channel; 0 picks I = target * pi * r^2 / albedo, the intensity at
  // which a Lambertian surface of `reference_albedo` facing a light at distance r has radiance
  // `target` (irradiance I / r^2, radiance albedo E / pi). The reference albedo 0.3 is the
  // diffuse-equivalent reflectance of a literature-parameter tooth as rendered (a frontal light
  // of I = 1.57e6 at 1 m gave a mean tooth radiance of ~0.15, i.e. albedo pi 0.15 / 1.57): so a
  // frontal light makes tooth pixels ~0.4, I ~ 4.2e6 for r = 1 m.
  double light_intensity = 0.0;
  double target_radiance = 0.4;
  double reference_albedo = 0.3;
};

// OpenCV world-to-camera [R|t] of a pinhole at `eye` looking at `target`, image y pointing
// along world -y (upright pictures with world y up). `eye` and `target` must differ and the
// view must not be vertical.
Eigen::Matrix<double, 3, 4> LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);

// Camera-frame point (x right, y down, z forward) of a world point.
Eigen::Vector3d ToCamera(const Camera& camera, const Eigen::Vector3d& world);
// Pixel coordinates (x, y) of a camera-frame point with z > 0; pixel (i, j) covers
// [i, i + 1) x [j, j + 1).
Eigen::Vector2d ProjectToPixel(const Camera& camera, const Eigen::Vector3d& in_camera);

// Cameras "center" (on +z from target), "left" (azimuth -side_angle: toward world -x, the
// patient's right, i.e. on the left as the center camera sees it) and "right", all aimed at
// `target`, sharing one focal length fitted so that the points of `fit` span at most `fill` of
// the frame in every camera; each camera's principal point is placed so that the projection of
// `fit` is centred in its frame. False with *error for options out of range or points behind
// a camera.
bool MakeCameras(const RigOptions& options, const Eigen::Vector3d& target,
                 const std::vector<Eigen::Vector3d>& fit, std::vector<Camera>* cameras,
                 std::string* error);

// Point lights "L00", "L01", ... on the sphere of radius light_distance around `target`,
// restricted to its frontal hemisphere (z > target.z, toward the cameras) unless
// options.full_sphere: a Fibonacci (golden-angle) spiral, uniform in solid angle. Names have at
// least two digits.
bool MakeLights(const RigOptions& options, const Eigen::Vector3d& target,
                std::vector<PointLight>* lights, std::string* error);

}  // namespace ivory

#endif  // IVORY_DATA_CAPTURE_RIG_H_
