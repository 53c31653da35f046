// OpenCV pinhole camera rays (ARCHITECTURE.md §2): x right, y down, z forward; pixel (i, j)
// covers [i, i+1) x [j, j+1).
#ifndef IVORY_RENDER_PINHOLE_CAMERA_H_
#define IVORY_RENDER_PINHOLE_CAMERA_H_

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "data/scene.h"

namespace ivory {

class PinholeCamera {
 public:
  explicit PinholeCamera(const Camera& camera)
      : camera_(camera),
        rotation_t_(camera.world_to_camera.leftCols<3>().transpose()),
        center_(-rotation_t_ * camera.world_to_camera.col(3)) {}

  const Eigen::Vector3d& center() const { return center_; }

  // Unit world direction through the image point (px, py), in pixels.
  Eigen::Vector3d Direction(double px, double py) const {
    const Eigen::Vector3d d_cam((px - camera_.cx) / camera_.fx, (py - camera_.cy) / camera_.fy,
                                1.0);
    return (rotation_t_ * d_cam).normalized();
  }

  // Projects a world point; returns false when it is behind the camera.
  bool Project(const Eigen::Vector3d& world, Eigen::Vector2d* pixel) const {
    const Eigen::Vector3d c =
        camera_.world_to_camera.leftCols<3>() * world + camera_.world_to_camera.col(3);
    if (c.z() <= 0) return false;
    *pixel = Eigen::Vector2d(camera_.fx * c.x() / c.z() + camera_.cx,
                             camera_.fy * c.y() / c.z() + camera_.cy);
    return true;
  }

 private:
  Camera camera_;
  Eigen::Matrix3d rotation_t_;
  Eigen::Vector3d center_;
};

}  // namespace ivory

#endif  // IVORY_RENDER_PINHOLE_CAMERA_H_
