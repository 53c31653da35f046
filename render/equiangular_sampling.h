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
// point on the ray at t = delta, at distance h from it, and the angle that [0, t_max] spans.
// t_max must be finite (the tracer connects only segments that end at a surface): the span's
// cross and dot products would be infinite.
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
    // The angle the segment spans is the one between (h, −delta) and (h, t_max − delta): one
    // atan2 of their cross and dot products, where two (each end's angle) cost 2 % of a render.
    const double a = -delta_, b = t_max - delta_;
    span_ = std::atan2(h_ * t_max, h_ * h_ + a * b);
  }

  // The distance for u in [0, 1) (inverse of the density's CDF): t = delta + h tan(θa + v) with
  // v = u · span and tan θa = −delta / h, by the angle-sum formula — one sincos, no atan2 or tan.
  double Sample(double u) const {
    const double v = u * span_;
    const double sin_v = std::sin(v), cos_v = std::cos(v);
    const double a = -delta_;
    // h cos v − a sin v = |(h, a)| cos(θa + v) > 0, as θa + v < π/2; rounding near π/2 may
    // make it ≤ 0, where t is at the far end.
    const double denominator = h_ * cos_v - a * sin_v;
    if (denominator <= 0) return t_max_;
    const double t = delta_ + h_ * (a * cos_v + h_ * sin_v) / denominator;
    return std::clamp(t, 0.0, t_max_);  // rounding near the ends
  }
  // The density at t in [0, t_max].
  double Pdf(double t) const {
    const double d = t - delta_;
    return h_ / (span_ * (h_ * h_ + d * d));
  }
  bool Valid() const { return span_ > 0; }  // false: an empty segment

 private:
  double t_max_ = 0, delta_ = 0, h_ = 1, span_ = 0;
};

}  // namespace ivory

#endif  // IVORY_RENDER_EQUIANGULAR_SAMPLING_H_
