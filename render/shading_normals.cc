#include "render/shading_normals.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

namespace ivory {
namespace {

// The angle between edge vectors a and b (any lengths), accurate for small and large angles.
double AngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace

std::vector<Eigen::Vector3d> AngleWeightedVertexNormals(
    const std::vector<Eigen::Vector3d>& positions, const std::vector<Eigen::Vector3i>& triangles) {
  std::vector<Eigen::Vector3d> sums(positions.size(), Eigen::Vector3d::Zero());
  for (const Eigen::Vector3i& tri : triangles) {
    const Eigen::Vector3d face =
        (positions[tri[1]] - positions[tri[0]]).cross(positions[tri[2]] - positions[tri[0]]);
    const double length = face.norm();
    if (!(length > 0)) continue;  // degenerate: no direction to contribute
    const Eigen::Vector3d unit = face / length;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& p = positions[tri[k]];
      const double angle =
          AngleBetween(positions[tri[(k + 1) % 3]] - p, positions[tri[(k + 2) % 3]] - p);
      sums[tri[k]] += angle * unit;
    }
  }
  // Vertices at one position (a UV seam, an unwelded file) pool their sums.
  std::map<std::tuple<double, double, double>, Eigen::Vector3d> pooled;
  for (size_t v = 0; v < positions.size(); ++v) {
    const Eigen::Vector3d& p = positions[v];
    auto [it, inserted] = pooled.emplace(std::make_tuple(p.x(), p.y(), p.z()), sums[v]);
    if (!inserted) it->second += sums[v];
  }
  std::vector<Eigen::Vector3d> normals(positions.size(), Eigen::Vector3d::Zero());
  for (size_t v = 0; v < positions.size(); ++v) {
    const Eigen::Vector3d& p = positions[v];
    const Eigen::Vector3d& sum = pooled.at(std::make_tuple(p.x(), p.y(), p.z()));
    const double length = sum.norm();
    if (length > 0) normals[v] = sum / length;
  }
  return normals;
}

Eigen::Vector3d InterpolateVertexNormal(const std::vector<Eigen::Vector3d>& vertex_normals,
                                        const Eigen::Vector3i& triangle, const double b[3],
                                        const Eigen::Vector3d& fallback) {
  const Eigen::Vector3d n = b[0] * vertex_normals[triangle[0]] +
                            b[1] * vertex_normals[triangle[1]] + b[2] * vertex_normals[triangle[2]];
  const double length = n.norm();
  return length > 1e-12 ? Eigen::Vector3d(n / length) : fallback;
}

}  // namespace ivory
