#include "data/mesh.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <tuple>

#include "tests/test_util.h"

namespace ivory {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::Vector3i;

// Independent of the code under test: the triangle's normal points away from `center`.
bool FacesAwayFrom(const TriangleMesh& m, int t, const Vector3d& center) {
  const Vector3d a = m.positions[m.triangles[t][0]], b = m.positions[m.triangles[t][1]],
                 c = m.positions[m.triangles[t][2]];
  return (b - a).cross(c - a).dot((a + b + c) / 3.0 - center) > 0;
}

// Axis-aligned cube [center - side/2, center + side/2]^3, outward counter-clockwise.
TriangleMesh MakeCube(double side, const Vector3d& center = Vector3d::Zero()) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) {
    m.positions.push_back(
        center + side * Vector3d((i & 1) - 0.5, ((i >> 1) & 1) - 0.5, ((i >> 2) & 1) - 0.5));
  }
  // Vertex i has x = bit 0, y = bit 1, z = bit 2. Each quad is counter-clockwise from outside.
  const int quads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
  }
  for (int t = 0; t < 12; ++t) EXPECT_TRUE(FacesAwayFrom(m, t, center)) << "cube triangle " << t;
  return m;
}

// Icosahedron subdivided `levels` times, vertices projected onto the sphere.
TriangleMesh MakeIcosphere(double radius, int levels, const Vector3d& center = Vector3d::Zero()) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vector3d> p = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                             {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                             {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                             {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                             {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                             {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (Vector3d& q : p) q.normalize();
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      p.push_back((p[a] + p[b]).normalized());
      return mid[key] = static_cast<int>(p.size()) - 1;
    };
    std::vector<Vector3i> g;
    for (const Vector3i& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]),
                c = midpoint(tri[2], tri[0]);
      g.emplace_back(tri[0], a, c);
      g.emplace_back(tri[1], b, a);
      g.emplace_back(tri[2], c, b);
      g.emplace_back(a, b, c);
    }
    f = std::move(g);
  }
  TriangleMesh m;
  for (const Vector3d& q : p) m.positions.push_back(center + radius * q);
  m.triangles = f;
  for (int i = 0; i < m.num_triangles(); ++i) {
    EXPECT_TRUE(FacesAwayFrom(m, i, center)) << "icosphere triangle " << i;
  }
  return m;
}

// Closed surface of a set of unit voxels (outward counter-clockwise), for concave shapes. The
// voxel set must not touch itself along an edge only.
TriangleMesh MakeVoxelMesh(const std::set<std::tuple<int, int, int>>& voxels) {
  TriangleMesh m;
  std::map<std::tuple<int, int, int>, int> index;
  auto vertex = [&](int x, int y, int z) {
    auto [it, inserted] = index.emplace(std::make_tuple(x, y, z), m.num_vertices());
    if (inserted) m.positions.emplace_back(x, y, z);
    return it->second;
  };
  for (const auto& [x, y, z] : voxels) {
    for (int axis = 0; axis < 3; ++axis) {
      for (int side = 0; side < 2; ++side) {
        int n[3] = {x, y, z};
        n[axis] += side ? 1 : -1;
        if (voxels.count({n[0], n[1], n[2]})) continue;
        // The face's four corners, in the plane axis = x[axis] + side.
        const int u = (axis + 1) % 3, w = (axis + 2) % 3;
        int c[4][3];
        const int du[4] = {0, 1, 1, 0}, dw[4] = {0, 0, 1, 1};
        for (int k = 0; k < 4; ++k) {
          int q[3] = {x, y, z};
          q[axis] += side;
          q[u] += du[k];
          q[w] += dw[k];
          std::copy(q, q + 3, c[k]);
        }
        int id[4];
        for (int k = 0; k < 4; ++k) id[k] = vertex(c[k][0], c[k][1], c[k][2]);
        // (u, w, axis) is right-handed, so (0,0)->(1,0)->(1,1) turns around +axis.
        if (side) {
          m.triangles.emplace_back(id[0], id[1], id[2]);
          m.triangles.emplace_back(id[0], id[2], id[3]);
        } else {
          m.triangles.emplace_back(id[0], id[2], id[1]);
          m.triangles.emplace_back(id[0], id[3], id[2]);
        }
      }
    }
  }
  return m;
}

// Tetrahedron on four points, oriented outward (by an orientation computed here).
TriangleMesh MakeTetrahedron(const std::array<Vector3d, 4>& p) {
  TriangleMesh m;
  m.positions.assign(p.begin(), p.end());
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  if ((p[1] - p[0]).cross(p[2] - p[0]).dot(p[3] - p[0]) < 0) {
    for (Vector3i& t : m.triangles) std::swap(t[1], t[2]);
  }
  return m;
}

TriangleMesh Flipped(TriangleMesh m) {
  for (Vector3i& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

// ---------------------------------------------------------------------------------------------

TEST(MeshTest, GeneratedMeshesAreClosed) {
  std::string why;
  EXPECT_TRUE(IsClosedAndConsistentlyOriented(MakeCube(1.0), &why)) << why;
  EXPECT_TRUE(IsClosedAndConsistentlyOriented(MakeIcosphere(1.0, 3), &why)) << why;
  EXPECT_TRUE(IsClosedAndConsistentlyOriented(MakeVoxelMesh({{0, 0, 0}, {1, 0, 0}}), &why)) << why;
}

TEST(MeshTest, ObjRoundTripIsExact) {
  TempDir dir;
  TriangleMesh sphere = MakeIcosphere(1.7, 2, Vector3d(0.1, -2.3, 1e-3));
  TriangleMesh cube = MakeCube(2.5, Vector3d(1.0 / 3.0, 0, -7));
  for (int v = 0; v < cube.num_vertices(); ++v) {
    cube.uvs.emplace_back(0.1 + v / 7.0, std::sqrt(v + 0.5));
  }
  for (const TriangleMesh* m : {&sphere, &cube}) {
    const std::string path = dir / "mesh.obj";
    std::string error;
    ASSERT_TRUE(WriteObj(path, *m, &error)) << error;
    TriangleMesh back;
    ASSERT_TRUE(LoadMesh(path, &back, &error)) << error;
    ASSERT_EQ(back.num_vertices(), m->num_vertices());
    ASSERT_EQ(back.num_triangles(), m->num_triangles());
    ASSERT_EQ(back.has_uvs(), m->has_uvs());
    for (int v = 0; v < m->num_vertices(); ++v) {
      EXPECT_EQ(back.positions[v], m->positions[v]) << "vertex " << v;
      if (m->has_uvs()) {
        EXPECT_EQ(back.uvs[v], m->uvs[v]) << "uv " << v;
      }
    }
    for (int t = 0; t < m->num_triangles(); ++t) {
      EXPECT_EQ(back.triangles[t], m->triangles[t]) << "triangle " << t;
    }
  }
  // Atomic writes leave no temporary file behind.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    ++files;
    EXPECT_EQ(e.path().filename(), "mesh.obj");
  }
  EXPECT_EQ(files, 1);
}

TEST(MeshTest, ObjQuadsNegativeIndicesAndUvSeams) {
  TempDir dir;
  // A unit cube as quads, the last face with relative indices; vertex 1 carries two different
  // UVs (a seam), which must split it without opening the surface.
  const std::string obj =
      "# cube\n"
      "o cube\n"
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n"
      "vt 0.125 0.0625\nvt 0.25 0.125\nvt 0.375 0.1875\nvt 0.5 0.25\n"
      "vt 0.625 0.3125\nvt 0.75 0.375\nvt 0.875 0.4375\nvt 1 0.5\nvt 0.5 0.5\n"
      "vn 0 0 1\n"
      "f 1/1 5/5 7/7 3/3\n"
      "f 2/2 4/4 8/8 6/6\n"
      "f 1/9 2/2 6/6 5/5\n"  // vertex 1 with UV 9: the seam
      "f 3/3 7/7 8/8 4/4\n"
      "f 1/1 3/3 4/4 2/2\n"
      "f -4/-5 -3/-4 -1/-2 -2/-3\n";
  WriteText(dir / "cube.obj", obj);
  TriangleMesh m;
  std::string error;
  ASSERT_TRUE(LoadMesh(dir / "cube.obj", &m, &error)) << error;
  EXPECT_EQ(m.num_triangles(), 12);
  ASSERT_TRUE(m.has_uvs());
  EXPECT_EQ(m.num_vertices(), 9);  // 8 positions + 1 seam copy
  for (int v = 0; v < 8; ++v) {
    EXPECT_EQ(m.positions[v], Vector3d(v & 1, (v >> 1) & 1, (v >> 2) & 1)) << "order kept";
  }
  EXPECT_EQ(m.positions[8], Vector3d(0, 0, 0));
  for (int v = 0; v < 8; ++v) EXPECT_EQ(m.uvs[v], Vector2d((v + 1) / 8.0, (v + 1) / 16.0));
  EXPECT_EQ(m.uvs[8], Vector2d(0.5, 0.5));
  std::string why;
  EXPECT_TRUE(IsClosedAndConsistentlyOriented(m, &why)) << why;
  EXPECT_NEAR(SignedVolume(m), 1.0, 1e-15);
}

TEST(MeshTest, StlTriangleSoupIsWelded) {
  TempDir dir;
  const double side = 2.0;
  const TriangleMesh cube = MakeCube(side, Vector3d(1, 2, 3));
  std::string stl = "solid cube\n";
  for (const Vector3i& t : cube.triangles) {
    const Vector3d a = cube.positions[t[0]], b = cube.positions[t[1]], c = cube.positions[t[2]];
    const Vector3d n = (b - a).cross(c - a).normalized();
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  " facet normal %g %g %g\n  outer loop\n   vertex %g %g %g\n   vertex %g %g "
                  "%g\n   vertex %g %g %g\n  endloop\n endfacet\n",
                  n.x(), n.y(), n.z(), a.x(), a.y(), a.z(), b.x(), b.y(), b.z(), c.x(), c.y(),
                  c.z());
    stl += buf;
  }
  stl += "endsolid cube\n";
  WriteText(dir / "cube.stl", stl);
  TriangleMesh m;
  std::string error;
  ASSERT_TRUE(LoadMesh(dir / "cube.stl", &m, &error)) << error;
  EXPECT_EQ(m.num_vertices(), 8);
  EXPECT_EQ(m.num_triangles(), 12);
  EXPECT_FALSE(m.has_uvs());
  std::string why;
  EXPECT_TRUE(IsClosedAndConsistentlyOriented(m, &why)) << why;
  EXPECT_NEAR(SignedVolume(m), side * side * side, 1e-12);
  Vector3d lo, hi;
  Bounds(m, &lo, &hi);
  EXPECT_EQ(lo, Vector3d(0, 1, 2));
  EXPECT_EQ(hi, Vector3d(2, 3, 4));
}

TEST(MeshTest, PlyKeepsVertexOrderAndOrientation) {
  TempDir dir;
  const double side = 0.5;
  const TriangleMesh cube = MakeCube(side, Vector3d(-1, 0, 0.25));
  std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
      "property float z\nelement face 12\nproperty list uchar int vertex_indices\n"
      "end_header\n";
  for (const Vector3d& p : cube.positions) {
    ply += std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "\n";
  }
  for (const Vector3i& t : cube.triangles) {
    ply += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) +
           "\n";
  }
  WriteText(dir / "cube.ply", ply);
  TriangleMesh m;
  std::string error;
  ASSERT_TRUE(LoadMesh(dir / "cube.ply", &m, &error)) << error;
  ASSERT_EQ(m.num_vertices(), 8);
  ASSERT_EQ(m.num_triangles(), 12);
  std::string why;
  EXPECT_TRUE(IsClosedAndConsistentlyOriented(m, &why)) << why;
  EXPECT_NEAR(SignedVolume(m), side * side * side, 1e-12);
  // Every loaded triangle is one of the file's triangles, up to rotation of its corners.
  auto canonical = [](const TriangleMesh& mesh, const Vector3i& t) {
    std::array<std::tuple<double, double, double>, 3> c;
    for (int k = 0; k < 3; ++k) {
      const Vector3d& p = mesh.positions[t[k]];
      c[k] = {p.x(), p.y(), p.z()};
    }
    std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
    return c;
  };
  std::set<std::array<std::tuple<double, double, double>, 3>> expected;
  for (const Vector3i& t : cube.triangles) expected.insert(canonical(cube, t));
  for (const Vector3i& t : m.triangles) EXPECT_TRUE(expected.count(canonical(m, t)));
  for (int v = 0; v < 8; ++v) EXPECT_EQ(m.positions[v], cube.positions[v]) << "vertex " << v;
  for (int t = 0; t < 12; ++t) EXPECT_EQ(m.triangles[t], cube.triangles[t]) << "triangle " << t;
}

TEST(MeshTest, OpenMeshIsReported) {
  TriangleMesh cube = MakeCube(1.0);
  cube.triangles.erase(cube.triangles.begin() + 3);
  std::string why;
  EXPECT_FALSE(IsClosedAndConsistentlyOriented(cube, &why));
  EXPECT_NE(why.find("edge ("), std::string::npos) << why;
  EXPECT_NE(why.find("not closed"), std::string::npos) << why;
  EXPECT_NE(why.find("used by 1 triangle"), std::string::npos) << why;
}

TEST(MeshTest, FlippedTriangleIsReported) {
  TriangleMesh sphere = MakeIcosphere(1.0, 2);
  std::swap(sphere.triangles[17][0], sphere.triangles[17][1]);
  std::string why;
  EXPECT_FALSE(IsClosedAndConsistentlyOriented(sphere, &why));
  EXPECT_NE(why.find("inconsistent orientation"), std::string::npos) << why;
  EXPECT_NE(why.find("17"), std::string::npos) << why;
}

TEST(MeshTest, NonManifoldEdgeIsReported) {
  TriangleMesh cube = MakeCube(1.0);
  // A fin on edge (0, 4) of the cube: three triangles now share it.
  cube.positions.emplace_back(-2, -2, 0);
  cube.triangles.emplace_back(0, 4, 8);
  std::string why;
  EXPECT_FALSE(IsClosedAndConsistentlyOriented(cube, &why));
  EXPECT_NE(why.find("non-manifold"), std::string::npos) << why;
  EXPECT_NE(why.find("used by 3 triangles"), std::string::npos) << why;
}

TEST(MeshTest, DegenerateAndDoubledFacesAreReported) {
  TriangleMesh cube = MakeCube(1.0);
  // A duplicate of vertex 2 at the same position makes triangle (0, 2, dup) degenerate.
  cube.positions.push_back(cube.positions[2]);
  cube.triangles[0] = Vector3i(0, 2, 8);
  std::string why;
  EXPECT_FALSE(IsClosedAndConsistentlyOriented(cube, &why));
  EXPECT_NE(why.find("degenerate"), std::string::npos) << why;

  TriangleMesh sheet;
  sheet.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  sheet.triangles = {{0, 1, 2}, {0, 2, 1}};
  EXPECT_FALSE(IsClosedAndConsistentlyOriented(sheet, &why));
  EXPECT_NE(why.find("doubled face"), std::string::npos) << why;

  TriangleMesh empty;
  EXPECT_FALSE(IsClosedAndConsistentlyOriented(empty, &why));
}

TEST(MeshTest, SphereVolumeWithinPolyhedralBounds) {
  const double r = 2.0;
  const TriangleMesh sphere = MakeIcosphere(r, 4);
  // The inscribed polyhedron lies between the sphere and the sphere tangent to its faces.
  double r_in = r;
  for (const Vector3i& t : sphere.triangles) {
    const Vector3d a = sphere.positions[t[0]], b = sphere.positions[t[1]],
                   c = sphere.positions[t[2]];
    r_in = std::min(r_in, std::abs((b - a).cross(c - a).normalized().dot(a)));
  }
  const double v = SignedVolume(sphere);
  EXPECT_LT(v, 4.0 / 3.0 * M_PI * r * r * r);
  EXPECT_GT(v, 4.0 / 3.0 * M_PI * r_in * r_in * r_in);
  EXPECT_GT(r_in, 0.99 * r);  // the bounds are tight enough to mean something
  EXPECT_NEAR(SignedVolume(Flipped(sphere)), -v, 1e-12 * v);
  // Translation does not change the volume.
  const TriangleMesh moved = MakeIcosphere(r, 4, Vector3d(100, -50, 20));
  EXPECT_NEAR(SignedVolume(moved), v, 1e-9 * v);
}

TEST(MeshTest, IsInsideSphereAndCube) {
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss;
  std::uniform_real_distribution<double> uniform(-1, 1);
  const TriangleMesh sphere = MakeIcosphere(1.0, 3);
  for (int i = 0; i < 50; ++i) {
    const Vector3d d = Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized();
    EXPECT_TRUE(IsInside(sphere, 0.95 * d)) << d.transpose();
    EXPECT_TRUE(IsInside(sphere, 0.3 * d)) << d.transpose();
    EXPECT_FALSE(IsInside(sphere, 1.05 * d)) << d.transpose();
    EXPECT_FALSE(IsInside(sphere, 30.0 * d)) << d.transpose();
  }
  EXPECT_TRUE(IsInside(sphere, Vector3d::Zero()));
  EXPECT_FALSE(IsInside(Flipped(sphere), Vector3d::Zero()));

  const TriangleMesh cube = MakeCube(2.0);
  for (int i = 0; i < 50; ++i) {
    const Vector3d p(uniform(rng), uniform(rng), uniform(rng));
    EXPECT_TRUE(IsInside(cube, 0.99 * p)) << p.transpose();
    Vector3d q = p;
    q[i % 3] = (i % 2 ? 1.0 : -1.0) * (1.01 + std::abs(p[i % 3]));
    EXPECT_FALSE(IsInside(cube, q)) << q.transpose();
  }
  // Points in line with edges and vertices, where a ray-parity test would graze.
  EXPECT_TRUE(IsInside(cube, Vector3d(0, 0, 0)));
  EXPECT_TRUE(IsInside(cube, Vector3d(0.5, 0.5, 0.5)));
  EXPECT_FALSE(IsInside(cube, Vector3d(2, 2, 2)));
  EXPECT_FALSE(IsInside(cube, Vector3d(1, 1, 3)));
}

TEST(MeshTest, NestedSpheres) {
  const TriangleMesh outer = MakeIcosphere(1.0, 3);
  std::string why;
  EXPECT_TRUE(IsNestedInside(MakeIcosphere(0.5, 3), outer, &why)) << why;
  EXPECT_TRUE(IsNestedInside(MakeIcosphere(0.3, 2, Vector3d(0.6, 0, 0)), outer, &why)) << why;
  // Poking out through the side.
  const TriangleMesh offset = MakeIcosphere(0.5, 3, Vector3d(0.7, 0, 0));
  EXPECT_FALSE(IsNestedInside(offset, outer, &why));
  EXPECT_NE(why.find("vertex "), std::string::npos) << why;
  EXPECT_NE(why.find("not inside"), std::string::npos) << why;
  // The named vertex really is outside.
  int v = -1;
  ASSERT_EQ(std::sscanf(why.c_str(), "vertex %d", &v), 1) << why;
  ASSERT_GE(v, 0);
  ASSERT_LT(v, offset.num_vertices());
  EXPECT_GT(offset.positions[v].norm(), 0.99) << why;
  // Entirely outside: no crossing, found by the winding number of a whole component.
  EXPECT_FALSE(IsNestedInside(MakeIcosphere(0.5, 2, Vector3d(3, 0, 0)), outer, &why));
  EXPECT_EQ(why.rfind("vertex 0 ", 0), 0u) << why;
  // The outer one is not inside the inner one.
  EXPECT_FALSE(IsNestedInside(outer, MakeIcosphere(0.5, 3), &why));
}

TEST(MeshTest, CrossingWithAllVerticesInside) {
  // A U-shaped outer surface: a base row of three voxels and two arms, with a gap between the
  // arms. The inner tetrahedron has its corners in the arms but its edges span the gap.
  std::set<std::tuple<int, int, int>> u = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0},
                                           {0, 2, 0}, {2, 1, 0}, {2, 2, 0}};
  const TriangleMesh outer = MakeVoxelMesh(u);
  std::string why;
  ASSERT_TRUE(IsClosedAndConsistentlyOriented(outer, &why)) << why;
  ASSERT_NEAR(SignedVolume(outer), 7.0, 1e-12);
  const TriangleMesh inner = MakeTetrahedron({Vector3d(0.5, 2.5, 0.3), Vector3d(2.5, 2.5, 0.3),
                                              Vector3d(0.5, 2.6, 0.7), Vector3d(2.5, 2.2, 0.6)});
  for (int v = 0; v < 4; ++v) ASSERT_TRUE(IsInside(outer, inner.positions[v])) << v;
  EXPECT_FALSE(IsNestedInside(inner, outer, &why));
  EXPECT_NE(why.find("crosses outer triangle"), std::string::npos) << why;

  // Tetrahedra within one arm and the base below it, and along the base, are nested.
  EXPECT_TRUE(IsNestedInside(MakeTetrahedron({Vector3d(0.5, 2.5, 0.3), Vector3d(0.2, 0.2, 0.3),
                                              Vector3d(0.9, 0.5, 0.7), Vector3d(0.5, 1.5, 0.6)}),
                             outer, &why))
      << why;
  EXPECT_TRUE(IsNestedInside(MakeTetrahedron({Vector3d(0.2, 0.2, 0.2), Vector3d(2.8, 0.2, 0.2),
                                              Vector3d(1.5, 0.8, 0.2), Vector3d(1.5, 0.5, 0.8)}),
                             outer, &why))
      << why;
  // Touching the outer surface counts as crossing.
  EXPECT_FALSE(IsNestedInside(MakeTetrahedron({Vector3d(0.5, 2.5, 0.0), Vector3d(0.8, 2.5, 0.3),
                                               Vector3d(0.5, 2.6, 0.7), Vector3d(0.5, 1.2, 0.6)}),
                              outer, &why));
}

TEST(MeshTest, CubeCornerPokingOut) {
  const TriangleMesh outer = MakeCube(2.0);
  std::string why;
  EXPECT_TRUE(IsNestedInside(MakeCube(1.0, Vector3d(0.4, 0.4, 0.4)), outer, &why)) << why;
  // The +y face pokes out: vertices 2, 3, 6, 7, of which 2 is the first.
  EXPECT_FALSE(IsNestedInside(MakeCube(1.0, Vector3d(0, 0.6, 0)), outer, &why));
  EXPECT_EQ(why.rfind("vertex 2 ", 0), 0u) << why;
}

TEST(MeshTest, NestingIsFastForLargeMeshes) {
  const TriangleMesh outer = MakeIcosphere(1.0, 5);   // 20480 triangles
  const TriangleMesh inner = MakeIcosphere(0.98, 5);  // 10242 vertices
  const auto start = std::chrono::steady_clock::now();
  std::string why;
  EXPECT_TRUE(IsNestedInside(inner, outer, &why)) << why;
  const TriangleMesh poking = MakeIcosphere(0.98, 5, Vector3d(0.05, 0, 0));
  EXPECT_FALSE(IsNestedInside(poking, outer, &why));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("IsNestedInside on 20480 x 20480 triangles, twice: %.3f s\n", seconds);
  // A brute-force O(n m) test takes tens of seconds here.
  EXPECT_LT(seconds, 5.0);
}

TEST(MeshTest, LoadErrorsNameTheFile) {
  TempDir dir;
  TriangleMesh m;
  std::string error;
  const std::string missing = dir / "missing.obj";
  EXPECT_FALSE(LoadMesh(missing, &m, &error));
  EXPECT_NE(error.find(missing), std::string::npos) << error;

  const std::string fbx = dir / "mesh.fbx";
  WriteText(fbx, "whatever");
  EXPECT_FALSE(LoadMesh(fbx, &m, &error));
  EXPECT_NE(error.find(fbx), std::string::npos) << error;
  EXPECT_NE(error.find("unsupported"), std::string::npos) << error;

  const std::string bad_obj = dir / "bad.obj";
  WriteText(bad_obj, "v 0 0 0\nv 1 0 0\nv 0 1 zero\nf 1 2 3\n");
  EXPECT_FALSE(LoadMesh(bad_obj, &m, &error));
  EXPECT_NE(error.find(bad_obj + ":3:"), std::string::npos) << error;

  const std::string range_obj = dir / "range.obj";
  WriteText(range_obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n");
  EXPECT_FALSE(LoadMesh(range_obj, &m, &error));
  EXPECT_NE(error.find(range_obj + ":4:"), std::string::npos) << error;

  const std::string no_faces = dir / "points.obj";
  WriteText(no_faces, "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  EXPECT_FALSE(LoadMesh(no_faces, &m, &error));
  EXPECT_NE(error.find("no triangles"), std::string::npos) << error;

  const std::string bad_ply = dir / "bad.ply";
  WriteText(bad_ply, "this is not a ply file\n");
  EXPECT_FALSE(LoadMesh(bad_ply, &m, &error));
  EXPECT_NE(error.find(bad_ply), std::string::npos) << error;

  EXPECT_FALSE(WriteObj(dir / "no/such/dir/out.obj", MakeCube(1.0), &error));
  EXPECT_NE(error.find("out.obj"), std::string::npos) << error;
}

}  // namespace
}  // namespace ivory
