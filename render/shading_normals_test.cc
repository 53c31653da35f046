#include "render/shading_normals.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "data/mesh.h"
#include "data/tooth_geometry.h"
#include "model/constants.h"
#include "tests/test_scenes.h"

namespace ivory {
namespace {

using Eigen::Vector3d;

double AngleDegrees(const Vector3d& a, const Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / kPi;
}

// A box's corner touches one triangle of some faces and two of others (the diagonal split):
// weights by triangle count or area would tilt its normal; the angle at the corner is 90° on
// every face, so angle weights give exactly the diagonal, whatever the box's proportions.
TEST(ShadingNormalsTest, BoxCornersGetTheDiagonalWhateverTheSplit) {
  const TriangleMesh box = testing::MakeBox({0, 0, 0}, {1, 2, 3});
  const Vector3d centre(0.5, 1, 1.5);
  const std::vector<Vector3d> n = AngleWeightedVertexNormals(box.positions, box.triangles);
  ASSERT_EQ(n.size(), box.positions.size());
  for (size_t v = 0; v < n.size(); ++v) {
    const Vector3d expected = (box.positions[v] - centre).cwiseSign() / std::sqrt(3.0);
    EXPECT_LT((n[v] - expected).norm(), 1e-12) << "vertex " << v << ": " << n[v].transpose();
  }
}

// On a coarse icosphere (320 triangles, edges of ~18°) the interpolated normal at any point of
// a triangle is within a degree of the sphere's normal there (measured: 0.6°), where the
// facet's own normal is off by up to 10.8°.
TEST(ShadingNormalsTest, CoarseSphereInterpolatedNormalMatchesTheSphere) {
  const TriangleMesh sphere = testing::MakeSphere(Vector3d::Zero(), 2.0, 2);
  const std::vector<Vector3d> n = AngleWeightedVertexNormals(sphere.positions, sphere.triangles);
  double worst_interpolated = 0, worst_face = 0;
  for (const Eigen::Vector3i& tri : sphere.triangles) {
    const Vector3d& a = sphere.positions[tri[0]];
    const Vector3d& b = sphere.positions[tri[1]];
    const Vector3d& c = sphere.positions[tri[2]];
    const Vector3d face = (b - a).cross(c - a).normalized();
    for (int i = 0; i <= 8; ++i) {
      for (int j = 0; i + j <= 8; ++j) {
        const double bary[3] = {i / 8.0, j / 8.0, 1 - (i + j) / 8.0};
        const Vector3d p = bary[0] * a + bary[1] * b + bary[2] * c;
        const Vector3d analytic = p.normalized();
        const Vector3d smooth = InterpolateVertexNormal(n, tri, bary, face);
        EXPECT_NEAR(smooth.norm(), 1, 1e-12);
        worst_interpolated = std::max(worst_interpolated, AngleDegrees(smooth, analytic));
        worst_face = std::max(worst_face, AngleDegrees(face, analytic));
      }
    }
  }
  std::printf("worst angle to the sphere's normal: interpolated %.4f°, facet %.3f°\n",
              worst_interpolated, worst_face);
  EXPECT_LT(worst_interpolated, 1.0);
  EXPECT_GT(worst_face, 10 * worst_interpolated);
}

// The closed enamel grid of a procedural tooth (poles, concave and flat parts): every vertex
// normal is unit and points outward: a step along it leaves the solid, a step against it
// enters.
TEST(ShadingNormalsTest, ToothEnamelVertexNormalsPointOutward) {
  for (ToothType type : {ToothType::kCentralIncisor, ToothType::kFirstMolar}) {
    const TriangleMesh enamel = MakeTooth(type).enamel;
    const std::vector<Vector3d> n = AngleWeightedVertexNormals(enamel.positions, enamel.triangles);
    int wrong = 0;
    for (int v = 0; v < enamel.num_vertices(); ++v) {
      ASSERT_NEAR(n[v].norm(), 1, 1e-12) << ToothTypeName(type) << " vertex " << v;
      const Vector3d& p = enamel.positions[v];
      if (IsInside(enamel, p + 0.02 * n[v]) || !IsInside(enamel, p - 0.02 * n[v])) ++wrong;
    }
    EXPECT_EQ(wrong, 0) << ToothTypeName(type) << " of " << enamel.num_vertices();
  }
}

// Vertices at one position (a UV seam, an STL soup read without welding) share one normal: a
// split would show as a crease along the seam.
TEST(ShadingNormalsTest, DuplicatedVerticesShareTheWeldedNormal) {
  const TriangleMesh welded = testing::MakeSphere(Vector3d::Zero(), 1.0, 1);
  TriangleMesh split = welded;
  const int copy = split.num_vertices();
  split.positions.push_back(split.positions[0]);
  int moved = 0;
  for (Eigen::Vector3i& tri : split.triangles) {
    for (int k = 0; k < 3 && moved < 2; ++k) {
      if (tri[k] == 0) {
        tri[k] = copy;
        ++moved;
      }
    }
  }
  ASSERT_EQ(moved, 2);
  const std::vector<Vector3d> a = AngleWeightedVertexNormals(welded.positions, welded.triangles);
  const std::vector<Vector3d> b = AngleWeightedVertexNormals(split.positions, split.triangles);
  EXPECT_LT((b[0] - a[0]).norm(), 1e-12);
  EXPECT_LT((b[copy] - a[0]).norm(), 1e-12);
}

// A degenerate triangle has no direction: it changes nothing, and a vertex only it touches
// gets no normal.
TEST(ShadingNormalsTest, DegenerateTrianglesAddNothing) {
  const TriangleMesh sphere = testing::MakeSphere(Vector3d::Zero(), 1.0, 1);
  TriangleMesh with_sliver = sphere;
  with_sliver.positions.push_back(sphere.positions[0]);  // a second copy of vertex 0's position
  with_sliver.positions.push_back({5, 5, 5});            // touched by the sliver only
  const int copy = sphere.num_vertices(), lone = copy + 1;
  with_sliver.triangles.push_back({0, lone, lone});
  const std::vector<Vector3d> a = AngleWeightedVertexNormals(sphere.positions, sphere.triangles);
  const std::vector<Vector3d> b =
      AngleWeightedVertexNormals(with_sliver.positions, with_sliver.triangles);
  for (int v = 0; v < sphere.num_vertices(); ++v) EXPECT_LT((b[v] - a[v]).norm(), 1e-12) << v;
  EXPECT_LT((b[copy] - a[0]).norm(), 1e-12);
  EXPECT_EQ(b[lone], Vector3d::Zero());
}

TEST(ShadingNormalsTest, InterpolationIsExactAtVerticesAndFallsBackWhenNormalsCancel) {
  const std::vector<Vector3d> n = {Vector3d(0, 0, 1), Vector3d(1, 0, 0), Vector3d(0, 0, -1)};
  const Eigen::Vector3i tri(0, 1, 2);
  const Vector3d fallback(0, 1, 0);
  const double at_vertex[3] = {0, 1, 0};
  EXPECT_EQ(InterpolateVertexNormal(n, tri, at_vertex, fallback), n[1]);
  const double midway[3] = {0.25, 0.5, 0.25};
  EXPECT_LT((InterpolateVertexNormal(n, tri, midway, fallback) - Vector3d(1, 0, 0)).norm(), 1e-15);
  const double cancelling[3] = {0.5, 0, 0.5};
  EXPECT_EQ(InterpolateVertexNormal(n, tri, cancelling, fallback), fallback);
}

}  // namespace
}  // namespace ivory
