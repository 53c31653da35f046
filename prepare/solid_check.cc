#include "prepare/solid_check.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numeric>
#include <unordered_map>

namespace ivory {

std::string FormatNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

std::string FormatPoint(const Eigen::Vector3d& p) {
  return "(" + FormatNumber(p.x()) + ", " + FormatNumber(p.y()) + ", " + FormatNumber(p.z()) + ")";
}

uint64_t UndirectedEdgeKey(int a, int b) {
  return (uint64_t(uint32_t(std::min(a, b))) << 32) | uint32_t(std::max(a, b));
}

namespace {

double Orient(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
              const Eigen::Vector3d& d) {
  return (b - a).cross(c - a).dot(d - a);
}

// Segment pq crosses the interior of triangle abc (strictly: touching is not crossing). An
// end within a billionth of the segment's length of the triangle's plane touches it: in a flat
// region (a cut's cap) the orientations of coplanar points are rounding noise of either sign.
bool SegmentCrossesTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& q,
                            const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                            const Eigen::Vector3d& c) {
  const double dp = Orient(a, b, c, p), dq = Orient(a, b, c, q);
  if (!((dp > 0 && dq < 0) || (dp < 0 && dq > 0))) return false;
  const double touching = 1e-9 * (b - a).cross(c - a).norm() * (q - p).norm();
  if (std::abs(dp) <= touching || std::abs(dq) <= touching) return false;
  const double u = Orient(p, q, a, b), v = Orient(p, q, b, c), w = Orient(p, q, c, a);
  return (u > 0 && v > 0 && w > 0) || (u < 0 && v < 0 && w < 0);
}

bool TrianglesCross(const std::array<Eigen::Vector3d, 3>& s,
                    const std::array<Eigen::Vector3d, 3>& t) {
  for (int k = 0; k < 3; ++k) {
    if (SegmentCrossesTriangle(s[k], s[(k + 1) % 3], t[0], t[1], t[2])) return true;
    if (SegmentCrossesTriangle(t[k], t[(k + 1) % 3], s[0], s[1], s[2])) return true;
  }
  return false;
}

}  // namespace

EdgeCounts CountBadEdges(const TriangleMesh& mesh) {
  struct Use {
    int count = 0;
    int forward = 0;
  };
  std::unordered_map<uint64_t, Use> edges;
  edges.reserve(size_t(mesh.num_triangles()) * 3);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      Use& u = edges[UndirectedEdgeKey(a, b)];
      ++u.count;
      u.forward += a < b;
    }
  }
  EdgeCounts counts;
  for (const auto& [key, u] : edges) {
    if (u.count == 1) {
      ++counts.open;
    } else if (u.count > 2) {
      ++counts.non_manifold;
    } else if (u.forward != 1) {
      ++counts.misoriented;
    }
  }
  return counts;
}

int CountNonManifoldVertices(const TriangleMesh& mesh) {
  // Around each vertex, triangles sharing an edge through it are in one fan.
  std::vector<std::vector<int>> incident(mesh.num_vertices());
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    for (int k = 0; k < 3; ++k) incident[mesh.triangles[t][k]].push_back(t);
  }
  int count = 0;
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    const std::vector<int>& tris = incident[v];
    if (tris.empty()) continue;
    std::vector<int> parent(tris.size());
    std::iota(parent.begin(), parent.end(), 0);
    auto root = [&](int i) {
      while (parent[i] != i) i = parent[i] = parent[parent[i]];
      return i;
    };
    std::unordered_map<int, int> first_with_neighbour;  // other vertex -> fan member
    for (size_t i = 0; i < tris.size(); ++i) {
      const Eigen::Vector3i& f = mesh.triangles[tris[i]];
      for (int k = 0; k < 3; ++k) {
        if (f[k] == v) continue;
        auto [it, inserted] = first_with_neighbour.emplace(f[k], int(i));
        if (!inserted) parent[root(int(i))] = root(it->second);
      }
    }
    int fans = 0;
    for (size_t i = 0; i < tris.size(); ++i) fans += root(int(i)) == int(i);
    count += fans > 1;
  }
  return count;
}

std::vector<std::pair<int, int>> FindSelfIntersections(const TriangleMesh& mesh, int max_pairs) {
  std::vector<std::pair<int, int>> pairs;
  const int nt = mesh.num_triangles();
  if (nt < 2) return pairs;
  Eigen::Vector3d lo, hi;
  Bounds(mesh, &lo, &hi);
  const Eigen::Vector3d extent = (hi - lo).cwiseMax(1e-12);
  // About two triangles per cell.
  const double cell = std::cbrt(2.0 * extent.prod() / nt);
  int dims[3];
  for (int k = 0; k < 3; ++k) dims[k] = std::clamp(int(std::ceil(extent[k] / cell)), 1, 256);
  auto coord = [&](double x, int k) {
    return std::clamp(int(std::floor((x - lo[k]) / extent[k] * dims[k])), 0, dims[k] - 1);
  };
  std::vector<std::array<int, 6>> range(nt);
  std::vector<std::vector<int>> cells(size_t(dims[0]) * dims[1] * dims[2]);
  auto corners = [&](int t) {
    const Eigen::Vector3i& f = mesh.triangles[t];
    return std::array<Eigen::Vector3d, 3>{mesh.positions[f[0]], mesh.positions[f[1]],
                                          mesh.positions[f[2]]};
  };
  for (int t = 0; t < nt; ++t) {
    const auto c = corners(t);
    const Eigen::Vector3d blo = c[0].cwiseMin(c[1]).cwiseMin(c[2]);
    const Eigen::Vector3d bhi = c[0].cwiseMax(c[1]).cwiseMax(c[2]);
    for (int k = 0; k < 3; ++k) {
      range[t][k] = coord(blo[k], k);
      range[t][k + 3] = coord(bhi[k], k);
    }
    for (int z = range[t][2]; z <= range[t][5]; ++z) {
      for (int y = range[t][1]; y <= range[t][4]; ++y) {
        for (int x = range[t][0]; x <= range[t][3]; ++x) {
          cells[(size_t(z) * dims[1] + y) * dims[0] + x].push_back(t);
        }
      }
    }
  }
  std::vector<int> stamp(nt, -1);
  for (int t = 0; t < nt && int(pairs.size()) < max_pairs; ++t) {
    const auto ct = corners(t);
    const Eigen::Vector3i& ft = mesh.triangles[t];
    const Eigen::Vector3d tlo = ct[0].cwiseMin(ct[1]).cwiseMin(ct[2]);
    const Eigen::Vector3d thi = ct[0].cwiseMax(ct[1]).cwiseMax(ct[2]);
    for (int z = range[t][2]; z <= range[t][5]; ++z) {
      for (int y = range[t][1]; y <= range[t][4]; ++y) {
        for (int x = range[t][0]; x <= range[t][3]; ++x) {
          for (int s : cells[(size_t(z) * dims[1] + y) * dims[0] + x]) {
            if (s <= t || stamp[s] == t || int(pairs.size()) >= max_pairs) continue;
            stamp[s] = t;
            const Eigen::Vector3i& fs = mesh.triangles[s];
            bool adjacent = false;
            for (int i = 0; i < 3; ++i) {
              for (int j = 0; j < 3; ++j) adjacent = adjacent || ft[i] == fs[j];
            }
            if (adjacent) continue;
            const auto cs = corners(s);
            const Eigen::Vector3d slo = cs[0].cwiseMin(cs[1]).cwiseMin(cs[2]);
            const Eigen::Vector3d shi = cs[0].cwiseMax(cs[1]).cwiseMax(cs[2]);
            if ((slo.array() > thi.array()).any() || (shi.array() < tlo.array()).any()) continue;
            if (TrianglesCross(ct, cs)) pairs.emplace_back(t, s);
          }
        }
      }
    }
  }
  return pairs;
}

std::string CheckSolid(const std::string& path, const TriangleMesh& mesh,
                       const SolidCheckOptions& options) {
  if (mesh.num_triangles() == 0) return path + ": empty: the mesh has no triangles";
  const EdgeCounts edges = CountBadEdges(mesh);
  if (edges.open > 0 || edges.non_manifold > 0) {
    return path + ": not closed: " + std::to_string(edges.open) +
           " open edges (used by one triangle) and " + std::to_string(edges.non_manifold) +
           " non-manifold edges (used by more than two); a solid must be watertight";
  }
  if (edges.misoriented > 0) {
    return path + ": inconsistently oriented: " + std::to_string(edges.misoriented) +
           " edges are traversed twice in the same direction (some triangles are flipped)";
  }
  Eigen::Vector3d lo, hi;
  Bounds(mesh, &lo, &hi);
  const double extent = (hi - lo).maxCoeff();
  if (!(extent >= options.min_extent_mm && extent <= options.max_extent_mm)) {
    std::string units;
    if (extent * 1000 >= options.min_extent_mm && extent * 1000 <= options.max_extent_mm) {
      units = "; it looks like metres: scale by 1000 (--scale=1000)";
    } else if (extent / 1000 >= options.min_extent_mm && extent / 1000 <= options.max_extent_mm) {
      units = "; it looks like micrometres: scale by 0.001 (--scale=0.001)";
    }
    return path + ": units: the largest extent of its bounding box is " + FormatNumber(extent) +
           " but a tooth is 5-30 mm long (accepted: " + FormatNumber(options.min_extent_mm) + "-" +
           FormatNumber(options.max_extent_mm) + " mm)" + units;
  }
  const double volume = SignedVolume(mesh);
  if (!(volume > 0)) {
    return path + ": inverted: signed volume " + FormatNumber(volume) +
           " mm^3 is not positive (the triangles face inward; flip their winding)";
  }
  if (options.check_self_intersections) {
    const auto pairs = FindSelfIntersections(mesh, 16);
    if (!pairs.empty()) {
      return path + ": self-intersecting: triangles " + std::to_string(pairs[0].first) + " and " +
             std::to_string(pairs[0].second) + " cross" +
             (pairs.size() > 1 ? " (and " + std::to_string(pairs.size() - 1) +
                                     (pairs.size() >= 16 ? "+" : "") + " more pairs)"
                               : "");
    }
  }
  return "";
}

TriangleMesh CompactVertices(const TriangleMesh& mesh) {
  std::vector<int> remap(mesh.num_vertices(), -1);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) remap[t[k]] = 0;
  }
  TriangleMesh out;
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    if (remap[v] < 0) continue;
    remap[v] = out.num_vertices();
    out.positions.push_back(mesh.positions[v]);
    if (mesh.has_uvs()) out.uvs.push_back(mesh.uvs[v]);
  }
  for (const Eigen::Vector3i& t : mesh.triangles) {
    out.triangles.emplace_back(remap[t[0]], remap[t[1]], remap[t[2]]);
  }
  return out;
}

std::vector<TriangleMesh> ConnectedShells(const TriangleMesh& mesh) {
  std::vector<int> parent(mesh.num_vertices());
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 1; k < 3; ++k) parent[root(t[k])] = root(t[0]);
  }
  std::unordered_map<int, int> shell_of_root;
  std::vector<TriangleMesh> shells;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    auto [it, inserted] = shell_of_root.emplace(root(t[0]), int(shells.size()));
    if (inserted) {
      shells.emplace_back();
      shells.back().positions = mesh.positions;
    }
    shells[it->second].triangles.push_back(t);
  }
  for (TriangleMesh& s : shells) s = CompactVertices(s);
  return shells;
}

}  // namespace ivory
