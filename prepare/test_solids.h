// Test solids of a tooth of revolution (elliptic sections, long axis +z), as a micro-CT
// segmentation publishes them: an enamel cap and a dentin body that share the dentin-enamel
// junction (the same vertices), a bare root ending in a sharp apex (a cone of half-angle about
// 23 degrees), and a pulp canal (an inner, inward-facing shell of the dentin solid).
#ifndef IVORY_PREPARE_TEST_SOLIDS_H_
#define IVORY_PREPARE_TEST_SOLIDS_H_

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "data/mesh.h"
#include "data/tooth_geometry.h"

namespace ivory {
namespace test_solids {

constexpr double kRootLength = 13.0;  // apex at z = -kRootLength
constexpr double kCervicalRadius = 3.5;
constexpr double kDentinTip = 7.0;  // the junction's top
constexpr double kCrownTip = 10.0;
constexpr double kEllipse = 0.75;  // y radius / x radius (the crown is wider in x)
constexpr int kSegments = 32;

// A closed surface through `rings` (each kSegments points, in order along the surface) between
// two poles. Every quad is split by the diagonal from its lower-z ring's vertex j to the other
// ring's vertex j + 1, so that two meshes through the same rings in opposite order have the
// same triangles; oriented outward (positive signed volume).
inline TriangleMesh RingMesh(const Eigen::Vector3d& first_pole,
                             const std::vector<std::vector<Eigen::Vector3d>>& rings,
                             const Eigen::Vector3d& last_pole) {
  TriangleMesh m;
  m.positions.push_back(first_pole);
  for (const auto& r : rings) m.positions.insert(m.positions.end(), r.begin(), r.end());
  m.positions.push_back(last_pole);
  const int last = m.num_vertices() - 1;
  auto v = [&](int i, int j) { return 1 + i * kSegments + (j % kSegments); };
  for (int j = 0; j < kSegments; ++j) m.triangles.emplace_back(0, v(0, j + 1), v(0, j));
  for (int i = 0; i + 1 < int(rings.size()); ++i) {
    const bool ascending = rings[i + 1][0].z() > rings[i][0].z();
    for (int j = 0; j < kSegments; ++j) {
      if (ascending) {  // diagonal (i, j) - (i + 1, j + 1)
        m.triangles.emplace_back(v(i, j), v(i, j + 1), v(i + 1, j + 1));
        m.triangles.emplace_back(v(i, j), v(i + 1, j + 1), v(i + 1, j));
      } else {  // diagonal (i + 1, j) - (i, j + 1)
        m.triangles.emplace_back(v(i, j), v(i, j + 1), v(i + 1, j));
        m.triangles.emplace_back(v(i, j + 1), v(i + 1, j + 1), v(i + 1, j));
      }
    }
  }
  const int n = int(rings.size());
  for (int j = 0; j < kSegments; ++j) m.triangles.emplace_back(v(n - 1, j), v(n - 1, j + 1), last);
  if (SignedVolume(m) < 0) {
    for (Eigen::Vector3i& t : m.triangles) std::swap(t[1], t[2]);
  }
  return m;
}

inline std::vector<Eigen::Vector3d> Ring(double z, double radius) {
  std::vector<Eigen::Vector3d> r;
  for (int j = 0; j < kSegments; ++j) {
    const double phi = 2 * M_PI * j / kSegments;
    r.emplace_back(radius * std::cos(phi), kEllipse * radius * std::sin(phi), z);
  }
  return r;
}

// z of the junction's ring k = 0 (the cervical line) .. kJunctionRings - 1.
constexpr int kJunctionRings = 12, kRootRings = 16, kCrownRings = 16;
inline double JunctionZ(int k) { return kDentinTip * std::sin(0.5 * M_PI * k / kJunctionRings); }
inline double JunctionRadius(double z) {
  return kCervicalRadius * std::sqrt(1 - (z / kDentinTip) * (z / kDentinTip)) *
         (1 + 0.3 * z / kDentinTip);
}
inline double CrownZ(int k) {  // k = 1 .. kCrownRings
  return kCrownTip * std::sin(0.5 * M_PI * k / (kCrownRings + 1));
}
inline double CrownRadius(double z) {
  return kCervicalRadius * (1 + 0.5 * std::sin(0.7 * M_PI * z / kCrownTip)) *
         std::sqrt(1 - (z / kCrownTip) * (z / kCrownTip));
}
// k = 1 .. kRootRings - 1; k = kRootRings is the cervical line. crowding > 1 crowds the rings
// toward the apex (1.8: the first ring 0.09 mm from the tip, of radius 0.04 mm).
inline double RootZ(int k, double crowding = 1.0) {
  return -kRootLength * (1 - std::pow(double(k) / kRootRings, crowding));
}
inline double RootRadius(double z) {
  return kCervicalRadius * std::sin(0.5 * M_PI * (z + kRootLength) / kRootLength);
}

inline std::vector<std::vector<Eigen::Vector3d>> JunctionRings() {
  std::vector<std::vector<Eigen::Vector3d>> rings;
  for (int k = 0; k < kJunctionRings; ++k)
    rings.push_back(Ring(JunctionZ(k), JunctionRadius(JunctionZ(k))));
  return rings;
}

// The cap: from the dentin's tip down the junction to the cervical line, up the crown.
inline TriangleMesh EnamelSolid() {
  auto dej = JunctionRings();
  std::vector<std::vector<Eigen::Vector3d>> rings(dej.rbegin(), dej.rend());
  for (int k = 1; k <= kCrownRings; ++k) rings.push_back(Ring(CrownZ(k), CrownRadius(CrownZ(k))));
  return RingMesh(Eigen::Vector3d(0, 0, kDentinTip), rings, Eigen::Vector3d(0, 0, kCrownTip));
}

// The canal: z from -kRootLength + 3 to 4, radius up to 0.6 mm.
inline TriangleMesh PulpSolid() {
  const double z0 = -kRootLength + 3, z1 = 4;
  std::vector<std::vector<Eigen::Vector3d>> rings;
  for (int k = 1; k <= 20; ++k) {
    const double t = k / 21.0;
    rings.push_back(Ring(z0 + t * (z1 - z0), 0.6 * std::sqrt(std::sin(M_PI * t))));
  }
  return RingMesh(Eigen::Vector3d(0, 0, z0), rings, Eigen::Vector3d(0, 0, z1));
}

// The dentin's outer shell: from the apex up the root to the cervical line, up the junction.
inline TriangleMesh DentinOuterShell(double apex_crowding = 1.0) {
  std::vector<std::vector<Eigen::Vector3d>> rings;
  for (int k = 1; k < kRootRings; ++k) {
    const double z = RootZ(k, apex_crowding);
    rings.push_back(Ring(z, RootRadius(z)));
  }
  for (const auto& r : JunctionRings()) rings.push_back(r);
  return RingMesh(Eigen::Vector3d(0, 0, -kRootLength), rings, Eigen::Vector3d(0, 0, kDentinTip));
}

// The dentin solid: the outer shell and the canal as an inward-facing inner shell.
inline TriangleMesh DentinSolid(bool with_canal = true) {
  TriangleMesh d = DentinOuterShell();
  if (!with_canal) return d;
  const TriangleMesh pulp = PulpSolid();
  const int base = d.num_vertices();
  d.positions.insert(d.positions.end(), pulp.positions.begin(), pulp.positions.end());
  for (const Eigen::Vector3i& t : pulp.triangles) {
    d.triangles.emplace_back(base + t[0], base + t[2], base + t[1]);
  }
  return d;
}

inline bool WriteAsciiStl(const std::string& path, const TriangleMesh& m) {
  FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return false;
  std::fprintf(f, "solid test\n");
  for (const Eigen::Vector3i& t : m.triangles) {
    const Eigen::Vector3d n = (m.positions[t[1]] - m.positions[t[0]])
                                  .cross(m.positions[t[2]] - m.positions[t[0]])
                                  .normalized();
    std::fprintf(f, "facet normal %.9g %.9g %.9g\nouter loop\n", n.x(), n.y(), n.z());
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& p = m.positions[t[k]];
      std::fprintf(f, "vertex %.9g %.9g %.9g\n", p.x(), p.y(), p.z());
    }
    std::fprintf(f, "endloop\nendfacet\n");
  }
  std::fprintf(f, "endsolid test\n");
  return std::fclose(f) == 0;
}

// Binary STL (float32), as most published segmentations come.
inline bool WriteBinaryStl(const std::string& path, const TriangleMesh& m) {
  std::ofstream out(path, std::ios::binary);
  char header[80] = "ivory test solid";
  out.write(header, 80);
  const uint32_t count = m.num_triangles();
  out.write(reinterpret_cast<const char*>(&count), 4);
  for (const Eigen::Vector3i& t : m.triangles) {
    const Eigen::Vector3d n = (m.positions[t[1]] - m.positions[t[0]])
                                  .cross(m.positions[t[2]] - m.positions[t[0]])
                                  .normalized();
    float values[12] = {float(n.x()), float(n.y()), float(n.z())};
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) values[3 + 3 * k + c] = float(m.positions[t[k]][c]);
    }
    out.write(reinterpret_cast<const char*>(values), sizeof values);
    const uint16_t attributes = 0;
    out.write(reinterpret_cast<const char*>(&attributes), 2);
  }
  return bool(out);
}

inline bool WriteAsciiPly(const std::string& path, const TriangleMesh& m) {
  FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return false;
  std::fprintf(f,
               "ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
               "property float z\nelement face %d\nproperty list uchar int vertex_indices\n"
               "end_header\n",
               m.num_vertices(), m.num_triangles());
  for (const Eigen::Vector3d& p : m.positions)
    std::fprintf(f, "%.9g %.9g %.9g\n", p.x(), p.y(), p.z());
  for (const Eigen::Vector3i& t : m.triangles) std::fprintf(f, "3 %d %d %d\n", t[0], t[1], t[2]);
  return std::fclose(f) == 0;
}

// Brute-force distance from p to the mesh (the reference the tests hold the grids to).
inline double DistanceToMesh(const Eigen::Vector3d& p, const TriangleMesh& m) {
  double best = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3i& t : m.triangles) {
    best = std::min(
        best, PointTriangleDistance(p, m.positions[t[0]], m.positions[t[1]], m.positions[t[2]]));
  }
  return best;
}

}  // namespace test_solids
}  // namespace ivory

#endif  // IVORY_PREPARE_TEST_SOLIDS_H_
