#include "data/capture_rig.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

namespace ivory {

Eigen::Matrix<double, 3, 4> LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();  // forward
  // Image down is world down, made orthogonal to the view direction.
  const Eigen::Vector3d down(0, -1, 0);
  const Eigen::Vector3d y = (down - z * z.dot(down)).normalized();
  const Eigen::Vector3d x = y.cross(z);  // right-handed: x = y x z
  Eigen::Matrix<double, 3, 4> m;
  m.row(0) << x.transpose(), -x.dot(eye);
  m.row(1) << y.transpose(), -y.dot(eye);
  m.row(2) << z.transpose(), -z.dot(eye);
  return m;
}

Eigen::Vector3d ToCamera(const Camera& camera, const Eigen::Vector3d& world) {
  return camera.world_to_camera.leftCols<3>() * world + camera.world_to_camera.col(3);
}

Eigen::Vector2d ProjectToPixel(const Camera& camera, const Eigen::Vector3d& q) {
  return {camera.fx * q.x() / q.z() + camera.cx, camera.fy * q.y() / q.z() + camera.cy};
}

bool MakeCameras(const RigOptions& options, const Eigen::Vector3d& target,
                 const std::vector<Eigen::Vector3d>& fit, std::vector<Camera>* cameras,
                 std::string* error) {
  if (options.cameras < 1 || options.cameras > 3) {
    *error = "cameras: " + std::to_string(options.cameras) +
             " is out of range [1, 3] (center, left, right)";
    return false;
  }
  if (options.width < 1 || options.height < 1) {
    *error = "width/height: " + std::to_string(options.width) + "x" +
             std::to_string(options.height) + " must be at least 1x1";
    return false;
  }
  if (!(options.camera_distance > 0) || !(options.fill > 0 && options.fill <= 1)) {
    *error = "camera_distance must be > 0 and fill in (0, 1]";
    return false;
  }
  const char* names[3] = {"center", "left", "right"};
  const double side = options.side_angle_deg * M_PI / 180.0;
  const double azimuth[3] = {0.0, -side, side};
  cameras->clear();
  for (int c = 0; c < options.cameras; ++c) {
    Camera cam;
    cam.name = names[c];
    cam.width = options.width;
    cam.height = options.height;
    const Eigen::Vector3d eye =
        target +
        options.camera_distance * Eigen::Vector3d(std::sin(azimuth[c]), 0.0, std::cos(azimuth[c]));
    cam.world_to_camera = LookAt(eye, target);
    cameras->push_back(cam);
  }
  // One focal length for all: the largest that keeps every point inside `fill` of each frame,
  // with each camera's principal point placed so that the points' projection is centred (an
  // oblique view of an arch is not symmetric about the aimed-at centre).
  std::vector<Eigen::Vector2d> mid(cameras->size());
  double f = 1e300;
  for (size_t c = 0; c < cameras->size(); ++c) {
    const Camera& cam = (*cameras)[c];
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    for (const Eigen::Vector3d& p : fit) {
      const Eigen::Vector3d q = ToCamera(cam, p);
      if (q.z() <= 1e-6) {
        *error = "a point to frame is behind camera " + cam.name;
        return false;
      }
      const Eigen::Vector2d n(q.x() / q.z(), q.y() / q.z());
      lo = lo.cwiseMin(n);
      hi = hi.cwiseMax(n);
    }
    if (fit.empty()) lo = hi = Eigen::Vector2d::Zero();
    mid[c] = 0.5 * (lo + hi);
    const Eigen::Vector2d range = hi - lo;
    if (range.x() > 0) f = std::min(f, options.fill * options.width / range.x());
    if (range.y() > 0) f = std::min(f, options.fill * options.height / range.y());
  }
  if (!(f < 1e300)) f = options.width;  // nothing to fit: a ~53-degree view
  for (size_t c = 0; c < cameras->size(); ++c) {
    Camera& cam = (*cameras)[c];
    cam.fx = cam.fy = f;
    cam.cx = 0.5 * options.width - f * mid[c].x();
    cam.cy = 0.5 * options.height - f * mid[c].y();
  }
  return true;
}

bool MakeLights(const RigOptions& options, const Eigen::Vector3d& target,
                std::vector<PointLight>* lights, std::string* error) {
  if (options.lights < 1 || options.lights > 10000) {
    *error = "lights: " + std::to_string(options.lights) + " is out of range [1, 10000]";
    return false;
  }
  if (!(options.light_distance > 0)) {
    *error = "light_distance must be > 0";
    return false;
  }
  const double r = options.light_distance;
  const double intensity = options.light_intensity > 0
                               ? options.light_intensity
                               : options.target_radiance * M_PI * r * r / options.reference_albedo;
  const int n = options.lights;
  const int digits = std::max(2, static_cast<int>(std::to_string(n - 1).size()));
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  // Full sphere: light i is spiral point (i * stride) mod n, the stride the integer nearest
  // n / golden ratio that is coprime to n, so consecutive lights jump between the hemispheres.
  int stride = 1;
  if (options.full_sphere && n > 2) {
    const int near = std::max(1, static_cast<int>(std::lround(n * 0.6180339887498949)));
    for (int d = 0; d < n; ++d) {
      for (int candidate : {near + d, near - d}) {
        if (candidate >= 1 && candidate < n && std::gcd(candidate, n) == 1) {
          stride = candidate;
          d = n;
          break;
        }
      }
    }
  }
  lights->clear();
  for (int i = 0; i < n; ++i) {
    const int j = static_cast<int>((static_cast<int64_t>(i) * stride) % n);
    // cos(theta) from the +z axis uniform in (0, 1] (or (-1, 1]): equal solid angle per light.
    const double ct = options.full_sphere ? 1.0 - 2.0 * (j + 0.5) / n : 1.0 - (j + 0.5) / n;
    const double st = std::sqrt(std::max(0.0, 1.0 - ct * ct));
    const double phi = golden * j;
    PointLight light;
    std::string number = std::to_string(i);
    light.name = "L" + std::string(digits - std::min<int>(digits, number.size()), '0') + number;
    light.position = target + r * Eigen::Vector3d(st * std::cos(phi), st * std::sin(phi), ct);
    light.intensity = Rgb::Constant(intensity);
    lights->push_back(light);
  }
  return true;
}

}  // namespace ivory
