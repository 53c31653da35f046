// Equiangular sampling of a distance along a ray segment towards a point light (Kulla and
// Fajardo 2012, "Importance Sampling Techniques for Path Tracing in Participating Media"): the
// density ∝ 1 / |x(t) − light|², exactly the inverse-square factor of the light connection, so
// that every segment of a path gets a light sample wherever its flight would have ended. Cycles
// combines it with distance sampling by MIS (its default volume sampling).
#ifndef IVORY_RENDER_EQUIANGULAR_SAMPLING_H_
#define IVORY_RENDER_EQUIANGULAR_SAMPLING_H_

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace ivory {

// The segment x(t) = origin + t dir, t in [0, t_max], seen from the light: the light's foot
// point on the ray at t = delta, at distance h from it, and the angles that [0, t_max] spans.
class EquiangularSegment {
 public:
  EquiangularSegment() = default;  // empty: not Valid()
  EquiangularSegment(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                     const Eigen::Vector3d& light, double t_max)
      : t_max_(t_max) {
    const Eigen::Vector3d to_light = light - origin;
    delta_ = to_light.dot(dir);
    // A light on the ray's line: h → 0 makes the density a delta; a floor keeps it finite (the
    // estimator stays unbiased for any h > 0, only its variance depends on it).
    h_ = std::max((to_light - delta_ * dir).norm(), 1e-9 * (1 + std::abs(delta_)));
    theta_a_ = std::atan2(-delta_, h_);
    theta_b_ = std::atan2(t_max - delta_, h_);
  }

  // The distance for u in [0, 1) (inverse of the density's CDF).
  double Sample(double u) const {
    const double t = delta_ + h_ * std::tan(theta_a_ + u * (theta_b_ - theta_a_));
    return std::clamp(t, 0.0, t_max_);  // rounding of tan near the ends
  }
  // The density at t in [0, t_max].
  double Pdf(double t) const {
    const double d = t - delta_;
    return h_ / ((theta_b_ - theta_a_) * (h_ * h_ + d * d));
  }
  bool Valid() const { return theta_b_ > theta_a_; }  // false: an empty segment

 private:
  double t_max_ = 0, delta_ = 0, h_ = 1, theta_a_ = 0, theta_b_ = 0;
};

}  // namespace ivory

#endif  // IVORY_RENDER_EQUIANGULAR_SAMPLING_H_
