// Local frames around a direction, used to turn a sampled (mu, phi) into a world direction.
#ifndef IVORY_MODEL_FRAME_H_
#define IVORY_MODEL_FRAME_H_

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace ivory {

// Orthonormal basis around unit vector n (Duff et al. 2017, "Building an Orthonormal Basis,
// Revisited", JCGT 6(1)): branchless and continuous except across n.z = 0's sign flip, with no
// precision loss near the poles. (t, b, n) is right-handed: t x b = n.
inline void BuildOrthonormalBasis(const Eigen::Vector3d& n, Eigen::Vector3d* t,
                                  Eigen::Vector3d* b) {
  const double sign = std::copysign(1.0, n.z());
  const double a = -1.0 / (sign + n.z());
  const double c = n.x() * n.y() * a;
  *t = Eigen::Vector3d(1.0 + sign * n.x() * n.x() * a, sign * c, -sign * n.x());
  *b = Eigen::Vector3d(c, sign + n.y() * n.y() * a, -n.y());
}

// Direction with cos(angle to axis) = mu and azimuth phi around unit `axis` (phi measured from
// the first basis vector of BuildOrthonormalBasis(axis)). mu is clamped to [-1, 1] so that
// round-off in a sampled mu cannot produce a NaN.
inline Eigen::Vector3d DirectionAround(const Eigen::Vector3d& axis, double mu, double phi) {
  mu = std::clamp(mu, -1.0, 1.0);
  const double sin_theta = std::sqrt(std::max(0.0, 1.0 - mu * mu));
  Eigen::Vector3d t, b;
  BuildOrthonormalBasis(axis, &t, &b);
  return sin_theta * (std::cos(phi) * t + std::sin(phi) * b) + mu * axis;
}

}  // namespace ivory

#endif  // IVORY_MODEL_FRAME_H_
