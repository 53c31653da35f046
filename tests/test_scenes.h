// Small analytic scenes for renderer and gradient tests: spheres and boxes as closed meshes,
// a camera looking at the origin, and scenes assembled in memory (no files).
#ifndef IVORY_TESTS_TEST_SCENES_H_
#define IVORY_TESTS_TEST_SCENES_H_

#include <cmath>
#include <map>
#include <utility>

#include <Eigen/Geometry>

#include "data/scene.h"

namespace ivory {
namespace testing {

// Icosphere of radius r around c, `subdivisions` loop subdivisions, outward orientation.
inline TriangleMesh MakeSphere(const Eigen::Vector3d& c, double r, int subdivisions = 3) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0},  {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t},  {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      mid[key] = static_cast<int>(v.size()) - 1;
      return static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> g;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]),
                d = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], a, d});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], d, b});
      g.push_back({a, b, d});
    }
    f.swap(g);
  }
  TriangleMesh mesh;
  for (const auto& p : v) mesh.positions.push_back(c + r * p);
  mesh.triangles = f;
  return mesh;
}

// Axis-aligned box [lo, hi], outward orientation.
inline TriangleMesh MakeBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) {
    m.positions.push_back({(i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(),
                           (i & 4) ? hi.z() : lo.z()});
  }
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

// A camera at `eye` looking at the origin, OpenCV frame (y down roughly = -world y).
inline Camera LookAtCamera(const std::string& name, const Eigen::Vector3d& eye, int width,
                           int height, double focal) {
  const Eigen::Vector3d z = (-eye).normalized();
  Eigen::Vector3d x = Eigen::Vector3d(0, -1, 0).cross(z);
  if (x.norm() < 1e-9) x = Eigen::Vector3d(1, 0, 0);
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.row(0) = x.transpose();
  r.row(1) = y.transpose();
  r.row(2) = z.transpose();
  Camera c;
  c.name = name;
  c.width = width;
  c.height = height;
  c.fx = c.fy = focal;
  c.cx = width / 2.0;
  c.cy = height / 2.0;
  c.world_to_camera.leftCols<3>() = r;
  c.world_to_camera.col(3) = -r * eye;
  return c;
}

inline Medium MakeMedium(const Rgb& sigma_t, const Rgb& albedo, double g1 = 0.6, double g2 = -0.3,
                         double beta = 0.8) {
  Medium m;
  m.sigma_t = sigma_t;
  m.albedo = albedo;
  m.phase.beta = Rgb::Constant(beta);
  m.phase.g1 = Rgb::Constant(g1);
  m.phase.g2 = Rgb::Constant(g2);
  return m;
}

// A tooth made of two concentric spheres (enamel radius re, dentin radius rd) at the origin.
inline Tooth MakeSphereTooth(double re, double rd, const Medium& enamel, const Medium& dentin,
                             int subdivisions = 3) {
  Tooth t;
  t.name = "sphere";
  t.enamel_mesh = MakeSphere(Eigen::Vector3d::Zero(), re, subdivisions);
  t.dentin_mesh = MakeSphere(Eigen::Vector3d::Zero(), rd, subdivisions);
  t.enamel = enamel;
  t.dentin = dentin;
  return t;
}

}  // namespace testing
}  // namespace ivory

#endif  // IVORY_TESTS_TEST_SCENES_H_
