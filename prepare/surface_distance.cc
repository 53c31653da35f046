#include "prepare/surface_distance.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <unordered_map>

namespace ivory {

Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                       int* feature) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    *feature = 0;
    return a;
  }
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {
    *feature = 1;
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    *feature = 3;
    return a + (d1 / (d1 - d3)) * ab;
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {
    *feature = 2;
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    *feature = 5;
    return a + (d2 / (d2 - d6)) * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    *feature = 4;
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  *feature = 6;
  return a + ab * (vb * denom) + ac * (vc * denom);
}

SurfaceDistance::SurfaceDistance(const TriangleMesh& mesh, double max_radius) : mesh_(mesh) {
  const int nt = mesh.num_triangles();
  face_normals_.resize(nt);
  vertex_normals_.assign(mesh.num_vertices(), Eigen::Vector3d::Zero());
  edge_normals_.resize(nt);
  std::unordered_map<uint64_t, Eigen::Vector3d> edge_sum;
  auto key = [](int a, int b) {
    return (uint64_t(uint32_t(std::min(a, b))) << 32) | uint32_t(std::max(a, b));
  };
  for (int t = 0; t < nt; ++t) {
    const Eigen::Vector3i& f = mesh.triangles[t];
    const Eigen::Vector3d n = (mesh.positions[f[1]] - mesh.positions[f[0]])
                                  .cross(mesh.positions[f[2]] - mesh.positions[f[0]])
                                  .normalized();
    face_normals_[t] = n;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& p = mesh.positions[f[k]];
      const Eigen::Vector3d e1 = (mesh.positions[f[(k + 1) % 3]] - p).normalized();
      const Eigen::Vector3d e2 = (mesh.positions[f[(k + 2) % 3]] - p).normalized();
      const double angle = std::acos(std::clamp(e1.dot(e2), -1.0, 1.0));
      vertex_normals_[f[k]] += angle * n;
      // Eigen's default constructor leaves a vector uninitialised: start from zero.
      edge_sum.try_emplace(key(f[k], f[(k + 1) % 3]), Eigen::Vector3d::Zero()).first->second += n;
    }
  }
  for (Eigen::Vector3d& n : vertex_normals_) n.normalize();
  for (int t = 0; t < nt; ++t) {
    const Eigen::Vector3i& f = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) {
      edge_normals_[t][k] = edge_sum[key(f[k], f[(k + 1) % 3])].normalized();
    }
  }

  Bounds(mesh, &lo_, &hi_);
  // Cells about as large as the search radius, but not so many that they outnumber the
  // triangles by much.
  const Eigen::Vector3d extent = (hi_ - lo_).cwiseMax(1e-12);
  cell_size_ = std::max(max_radius, std::cbrt(extent.prod() / std::max(nt, 1)));
  for (int k = 0; k < 3; ++k) {
    dims_[k] = std::clamp(static_cast<int>(std::ceil(extent[k] / cell_size_)), 1, 512);
  }
  const size_t cells = size_t(dims_[0]) * dims_[1] * dims_[2];
  start_.assign(cells + 1, 0);
  std::vector<std::array<int, 6>> ranges(nt);
  for (int t = 0; t < nt; ++t) {
    const Eigen::Vector3i& f = mesh.triangles[t];
    const Eigen::Vector3d blo =
        mesh.positions[f[0]].cwiseMin(mesh.positions[f[1]]).cwiseMin(mesh.positions[f[2]]);
    const Eigen::Vector3d bhi =
        mesh.positions[f[0]].cwiseMax(mesh.positions[f[1]]).cwiseMax(mesh.positions[f[2]]);
    for (int k = 0; k < 3; ++k) {
      ranges[t][k] = Cell(blo[k], k);
      ranges[t][k + 3] = Cell(bhi[k], k);
    }
  }
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int> fill;
    if (pass == 1) {
      std::partial_sum(start_.begin(), start_.end(), start_.begin());
      items_.resize(start_.back());
      fill.assign(start_.begin(), start_.end() - 1);
    }
    for (int t = 0; t < nt; ++t) {
      const auto& r = ranges[t];
      for (int z = r[2]; z <= r[5]; ++z) {
        for (int y = r[1]; y <= r[4]; ++y) {
          for (int x = r[0]; x <= r[3]; ++x) {
            const size_t c = (size_t(z) * dims_[1] + y) * dims_[0] + x;
            if (pass == 0) {
              ++start_[c + 1];
            } else {
              items_[fill[c]++] = t;
            }
          }
        }
      }
    }
  }
  stamp_.assign(nt, -1);
}

int SurfaceDistance::Cell(double x, int axis) const {
  return std::clamp(static_cast<int>(std::floor((x - lo_[axis]) / cell_size_)), 0, dims_[axis] - 1);
}

template <typename F>
void SurfaceDistance::ForEachNear(const Eigen::Vector3d& p, double radius, F f) const {
  if ((p.array() < lo_.array() - radius).any() || (p.array() > hi_.array() + radius).any()) {
    return;
  }
  ++query_;
  int a[3], b[3];
  for (int k = 0; k < 3; ++k) {
    a[k] = Cell(p[k] - radius, k);
    b[k] = Cell(p[k] + radius, k);
  }
  for (int z = a[2]; z <= b[2]; ++z) {
    for (int y = a[1]; y <= b[1]; ++y) {
      for (int x = a[0]; x <= b[0]; ++x) {
        const size_t c = (size_t(z) * dims_[1] + y) * dims_[0] + x;
        for (int i = start_[c]; i < start_[c + 1]; ++i) {
          const int t = items_[i];
          if (stamp_[t] == query_) continue;
          stamp_[t] = query_;
          const Eigen::Vector3i& v = mesh_.triangles[t];
          int feature;
          const Eigen::Vector3d q = ClosestPointOnTriangle(
              p, mesh_.positions[v[0]], mesh_.positions[v[1]], mesh_.positions[v[2]], &feature);
          const double d = (p - q).norm();
          if (d <= radius) f(t, q, feature, d);
        }
      }
    }
  }
}

Eigen::Vector3d SurfaceDistance::FeatureNormal(int triangle, int feature) const {
  if (feature < 3) return vertex_normals_[mesh_.triangles[triangle][feature]];
  if (feature < 6) return edge_normals_[triangle][feature - 3];
  return face_normals_[triangle];
}

SurfacePoint SurfaceDistance::Query(const Eigen::Vector3d& p, double radius) const {
  SurfacePoint result;
  double best = radius;
  int best_t = -1, best_feature = -1;
  ForEachNear(p, radius, [&](int t, const Eigen::Vector3d& q, int feature, double d) {
    if (d <= best) {
      best = d;
      best_t = t;
      best_feature = feature;
      result.closest = q;
    }
  });
  if (best_t < 0) return result;
  result.found = true;
  result.distance = best;
  result.triangle = best_t;
  result.pseudo_normal = FeatureNormal(best_t, best_feature);
  result.inside = (p - result.closest).dot(result.pseudo_normal) <= 0;
  return result;
}

Eigen::Vector3d SurfaceDistance::InwardDirection(const Eigen::Vector3d& p,
                                                 const SurfacePoint& nearest, double band) const {
  if (!nearest.found) return Eigen::Vector3d::Zero();
  // Below this a point is on the triangle: its direction is the feature's normal.
  const double on_surface = 1e-9 * std::max(1.0, (hi_ - lo_).maxCoeff());
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  ForEachNear(p, nearest.distance + band,
              [&](int t, const Eigen::Vector3d& q, int feature, double d) {
                const double w = 1 - (d - nearest.distance) / band;
                if (w <= 0) return;
                Eigen::Vector3d u;
                if (d <= on_surface) {
                  u = -FeatureNormal(t, feature);
                } else {
                  u = (nearest.inside ? p - q : q - p) / d;
                }
                sum += w * u;
              });
  const double norm = sum.norm();
  return norm > 0 ? (sum / norm).eval() : (-nearest.pseudo_normal).eval();
}

}  // namespace ivory
