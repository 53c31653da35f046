#include "render/triangle_geometry.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "model/constants.h"

namespace ivory {
namespace {

using Eigen::Vector3d;
using Feature = ClosestPointResult::Feature;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Deterministic random helpers (fixed seeds, so failures reproduce).
class Rng {
 public:
  explicit Rng(uint32_t seed) : engine_(seed) {}
  double Uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(engine_);
  }
  Vector3d InCube(double half) {
    return Vector3d(Uniform(-half, half), Uniform(-half, half), Uniform(-half, half));
  }
  Vector3d UnitVector() {
    for (;;) {
      const Vector3d v = InCube(1);
      const double n = v.norm();
      if (n > 0.1 && n <= 1) return v / n;
    }
  }

 private:
  std::mt19937 engine_;
};

double MinAngle(const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  auto angle = [](const Vector3d& p, const Vector3d& q, const Vector3d& r) {
    return std::acos(std::clamp((q - p).normalized().dot((r - p).normalized()), -1.0, 1.0));
  };
  return std::min({angle(a, b, c), angle(b, c, a), angle(c, a, b)});
}

// A random triangle with every angle at least 15 degrees, so region margins below stay clear.
void RandomTriangle(Rng* rng, Vector3d v[3]) {
  do {
    for (int i = 0; i < 3; ++i) v[i] = rng->InCube(1);
  } while (MinAngle(v[0], v[1], v[2]) < 15 * kPi / 180 ||
           TriangleNormal(v[0], v[1], v[2]).norm() < 0.2);
}

// ---------------------------------------------------------------------------------------------
// IntersectRayTriangle

class UnitTriangleTest : public ::testing::Test {
 protected:
  const Vector3d v0_{0, 0, 0}, v1_{1, 0, 0}, v2_{0, 1, 0};
};

TEST_F(UnitTriangleTest, HitAtKnownDistanceAndBarycentrics) {
  RayTriangleHit hit;
  ASSERT_TRUE(IntersectRayTriangle({0.2, 0.3, 5}, {0, 0, -1}, v0_, v1_, v2_, 0, kInf, &hit));
  EXPECT_NEAR(hit.t, 5, 1e-15);
  EXPECT_NEAR(hit.b0, 0.5, 1e-15);
  EXPECT_NEAR(hit.b1, 0.2, 1e-15);
  EXPECT_NEAR(hit.b2, 0.3, 1e-15);

  // t is in units of the direction's length.
  ASSERT_TRUE(IntersectRayTriangle({0.2, 0.3, 5}, {0, 0, -2}, v0_, v1_, v2_, 0, kInf, &hit));
  EXPECT_NEAR(hit.t, 2.5, 1e-15);

  // Oblique ray: from (0.1, 0.1, 1) along (0.1, 0.2, -1) the plane z = 0 is reached at t = 1,
  // at (0.2, 0.3, 0).
  ASSERT_TRUE(IntersectRayTriangle({0.1, 0.1, 1}, {0.1, 0.2, -1}, v0_, v1_, v2_, 0, kInf, &hit));
  EXPECT_NEAR(hit.t, 1, 1e-15);
  EXPECT_NEAR(hit.b1, 0.2, 1e-15);
  EXPECT_NEAR(hit.b2, 0.3, 1e-15);
}

TEST_F(UnitTriangleTest, TwoSidedAndBothOrientations) {
  RayTriangleHit hit;
  // From below (against the normal's side).
  ASSERT_TRUE(IntersectRayTriangle({0.2, 0.3, -4}, {0, 0, 1}, v0_, v1_, v2_, 0, kInf, &hit));
  EXPECT_NEAR(hit.t, 4, 1e-15);
  EXPECT_NEAR(hit.b1, 0.2, 1e-15);
  EXPECT_NEAR(hit.b2, 0.3, 1e-15);
  // Reversed winding: same hit, barycentrics follow their vertices.
  ASSERT_TRUE(IntersectRayTriangle({0.2, 0.3, 5}, {0, 0, -1}, v0_, v2_, v1_, 0, kInf, &hit));
  EXPECT_NEAR(hit.t, 5, 1e-15);
  EXPECT_NEAR(hit.b0, 0.5, 1e-15);
  EXPECT_NEAR(hit.b1, 0.3, 1e-15);
  EXPECT_NEAR(hit.b2, 0.2, 1e-15);
  ASSERT_TRUE(IntersectRayTriangle({0.2, 0.3, -4}, {0, 0, 1}, v0_, v2_, v1_, 0, kInf, &hit));
  EXPECT_NEAR(hit.t, 4, 1e-15);
}

TEST_F(UnitTriangleTest, MissesOutside) {
  RayTriangleHit hit;
  const Vector3d down(0, 0, -1);
  EXPECT_FALSE(IntersectRayTriangle({0.6, 0.6, 1}, down, v0_, v1_, v2_, 0, kInf, &hit));
  EXPECT_FALSE(IntersectRayTriangle({-0.01, 0.5, 1}, down, v0_, v1_, v2_, 0, kInf, &hit));
  EXPECT_FALSE(IntersectRayTriangle({0.5, -0.01, 1}, down, v0_, v1_, v2_, 0, kInf, &hit));
  EXPECT_FALSE(IntersectRayTriangle({1.01, 0, 1}, down, v0_, v1_, v2_, 0, kInf, &hit));
  // Just inside each edge still hits.
  EXPECT_TRUE(IntersectRayTriangle({0.49, 0.49, 1}, down, v0_, v1_, v2_, 0, kInf, &hit));
  EXPECT_TRUE(IntersectRayTriangle({0.01, 0.5, 1}, down, v0_, v1_, v2_, 0, kInf, &hit));
  EXPECT_TRUE(IntersectRayTriangle({0.5, 0.01, 1}, down, v0_, v1_, v2_, 0, kInf, &hit));
}

TEST_F(UnitTriangleTest, ParallelAndDegenerate) {
  RayTriangleHit hit;
  // In the plane, through the triangle.
  EXPECT_FALSE(IntersectRayTriangle({-1, 0.3, 0}, {1, 0, 0}, v0_, v1_, v2_, 0, kInf, &hit));
  // Above the plane, parallel.
  EXPECT_FALSE(IntersectRayTriangle({0.2, 0.2, 1}, {1, 1, 0}, v0_, v1_, v2_, -kInf, kInf, &hit));
  // Nearly parallel (sine 1e-14) through the interior: rejected as ill-conditioned rather than
  // returning a hit whose t and barycentrics carry no significant digits.
  EXPECT_FALSE(
      IntersectRayTriangle({-0.9, 0.3, 1e-14}, {1, 0, -1e-14}, v0_, v1_, v2_, 0, kInf, &hit));
  // A sliver of relative area 1e-14, hit head-on.
  EXPECT_FALSE(IntersectRayTriangle({0.5, 0, 1}, {0, 0, -1}, v0_, Vector3d(1, 1e-14, 0),
                                    Vector3d(2, 0, 0), 0, kInf, &hit));
  // Zero direction.
  EXPECT_FALSE(IntersectRayTriangle({0.2, 0.2, 1}, {0, 0, 0}, v0_, v1_, v2_, -kInf, kInf, &hit));
  // Collinear and coincident vertices.
  EXPECT_FALSE(
      IntersectRayTriangle({0.2, 0, 1}, {0, 0, -1}, v0_, v1_, Vector3d(2, 0, 0), 0, kInf, &hit));
  EXPECT_FALSE(IntersectRayTriangle({0, 0, 1}, {0, 0, -1}, v0_, v0_, v2_, 0, kInf, &hit));
}

TEST_F(UnitTriangleTest, RangeLimitsAreExclusive) {
  RayTriangleHit hit;
  const Vector3d o(0.2, 0.3, 5), d(0, 0, -1);
  EXPECT_FALSE(IntersectRayTriangle(o, d, v0_, v1_, v2_, 0, 5, &hit));
  EXPECT_TRUE(IntersectRayTriangle(o, d, v0_, v1_, v2_, 0, 5 + 1e-9, &hit));
  EXPECT_FALSE(IntersectRayTriangle(o, d, v0_, v1_, v2_, 5, kInf, &hit));
  EXPECT_TRUE(IntersectRayTriangle(o, d, v0_, v1_, v2_, 5 - 1e-9, kInf, &hit));
  // Behind the origin: t = -5.
  const Vector3d o_behind(0.2, 0.3, -5);
  EXPECT_FALSE(IntersectRayTriangle(o_behind, d, v0_, v1_, v2_, 0, kInf, &hit));
  ASSERT_TRUE(IntersectRayTriangle(o_behind, d, v0_, v1_, v2_, -10, kInf, &hit));
  EXPECT_NEAR(hit.t, -5, 1e-15);
}

// Rays built to hit known barycentrics at a known t on random triangles.
TEST(IntersectRayTriangleTest, RecoversConstructedHits) {
  Rng rng(7);
  int checked = 0;
  while (checked < 500) {
    Vector3d v[3];
    RandomTriangle(&rng, v);
    const double b1 = rng.Uniform(0.05, 0.9);
    const double b2 = rng.Uniform(0.05, 0.95 - b1);
    const double b0 = 1 - b1 - b2;
    const Vector3d x = b0 * v[0] + b1 * v[1] + b2 * v[2];
    const Vector3d d = rng.UnitVector() * rng.Uniform(0.5, 2);
    const Vector3d n = TriangleNormal(v[0], v[1], v[2]).normalized();
    if (std::abs(n.dot(d.normalized())) < 0.1) continue;  // near-grazing: poorly conditioned
    const double t = rng.Uniform(0.1, 3);
    RayTriangleHit hit;
    ASSERT_TRUE(IntersectRayTriangle(x - t * d, d, v[0], v[1], v[2], 0, kInf, &hit));
    EXPECT_NEAR(hit.t, t, 1e-12);
    EXPECT_NEAR(hit.b0, b0, 1e-12);
    EXPECT_NEAR(hit.b1, b1, 1e-12);
    EXPECT_NEAR(hit.b2, b2, 1e-12);
    ++checked;
  }
}

TEST_F(UnitTriangleTest, PlaneIntersectionOutsideTheTriangle) {
  RayTriangleHit hit;
  // Outside edge v1-v2 and behind the origin: plane hit at (0.7, 0.6, 0), t = -3.
  ASSERT_TRUE(IntersectRayTrianglePlane({0.7, 0.6, -3}, {0, 0, -1}, v0_, v1_, v2_, &hit));
  EXPECT_NEAR(hit.t, -3, 1e-15);
  EXPECT_NEAR(hit.b0, -0.3, 1e-15);
  EXPECT_NEAR(hit.b1, 0.7, 1e-15);
  EXPECT_NEAR(hit.b2, 0.6, 1e-15);
  EXPECT_FALSE(IntersectRayTriangle({0.7, 0.6, -3}, {0, 0, -1}, v0_, v1_, v2_, -kInf, kInf, &hit));
  // Parallel and degenerate still fail.
  EXPECT_FALSE(IntersectRayTrianglePlane({0.2, 0.2, 1}, {1, 1, 0}, v0_, v1_, v2_, &hit));
  EXPECT_FALSE(IntersectRayTrianglePlane({0, 0, 1}, {0, 0, -1}, v0_, v0_, v2_, &hit));
  // Inside, it agrees with IntersectRayTriangle.
  RayTriangleHit inside;
  ASSERT_TRUE(IntersectRayTriangle({0.2, 0.3, 5}, {0.1, 0, -1}, v0_, v1_, v2_, 0, kInf, &inside));
  ASSERT_TRUE(IntersectRayTrianglePlane({0.2, 0.3, 5}, {0.1, 0, -1}, v0_, v1_, v2_, &hit));
  EXPECT_EQ(hit.t, inside.t);
  EXPECT_EQ(hit.b1, inside.b1);
  EXPECT_EQ(hit.b2, inside.b2);
}

// ---------------------------------------------------------------------------------------------
// HitDistanceVertexGradient

TEST_F(UnitTriangleTest, HitDistanceGradientAnalytic) {
  // Raising vertex i by δ raises the plane under the hit by b_i δ, shortening a downward ray.
  const Vector3d d(0, 0, -1);
  RayTriangleHit hit;
  ASSERT_TRUE(IntersectRayTriangle({0.2, 0.3, 5}, d, v0_, v1_, v2_, 0, kInf, &hit));
  Vector3d g[3];
  HitDistanceVertexGradient(d, v0_, v1_, v2_, hit, g);
  EXPECT_NEAR((g[0] - Vector3d(0, 0, -0.5)).norm(), 0, 1e-15);
  EXPECT_NEAR((g[1] - Vector3d(0, 0, -0.2)).norm(), 0, 1e-15);
  EXPECT_NEAR((g[2] - Vector3d(0, 0, -0.3)).norm(), 0, 1e-15);
}

// Central differences with h = 1e-6; tolerance 1e-7 * (|grad| + 1) per component.
TEST(HitDistanceVertexGradientTest, MatchesCentralDifferences) {
  Rng rng(11);
  const double h = 1e-6;
  int checked = 0;
  while (checked < 300) {
    Vector3d v[3];
    RandomTriangle(&rng, v);
    const double b1 = rng.Uniform(0.1, 0.8);
    const double b2 = rng.Uniform(0.1, 0.9 - b1);
    const Vector3d x = (1 - b1 - b2) * v[0] + b1 * v[1] + b2 * v[2];
    const Vector3d d = rng.UnitVector() * rng.Uniform(0.5, 2);
    const Vector3d n = TriangleNormal(v[0], v[1], v[2]).normalized();
    if (std::abs(n.dot(d.normalized())) < 0.2) continue;
    const Vector3d o = x - rng.Uniform(0.5, 3) * d;
    RayTriangleHit hit;
    ASSERT_TRUE(IntersectRayTriangle(o, d, v[0], v[1], v[2], 0, kInf, &hit));
    Vector3d g[3];
    HitDistanceVertexGradient(d, v[0], v[1], v[2], hit, g);
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) {
        Vector3d vp[3] = {v[0], v[1], v[2]}, vm[3] = {v[0], v[1], v[2]};
        vp[i][k] += h;
        vm[i][k] -= h;
        RayTriangleHit hp, hm;
        ASSERT_TRUE(IntersectRayTriangle(o, d, vp[0], vp[1], vp[2], 0, kInf, &hp));
        ASSERT_TRUE(IntersectRayTriangle(o, d, vm[0], vm[1], vm[2], 0, kInf, &hm));
        const double fd = (hp.t - hm.t) / (2 * h);
        EXPECT_NEAR(g[i][k], fd, 1e-7 * (g[i].norm() + 1)) << "vertex " << i << " coord " << k;
      }
    }
    ++checked;
  }
}

// The same for plane hits outside the triangle (negative barycentrics), as used when a float hit
// on an edge misses in double: t is the plane's, and the formula holds there too.
TEST(HitDistanceVertexGradientTest, PlaneHitsOutsideMatchCentralDifferences) {
  Rng rng(19);
  const double h = 1e-6;
  int checked = 0;
  while (checked < 100) {
    Vector3d v[3];
    RandomTriangle(&rng, v);
    const double b1 = rng.Uniform(-0.5, 1.2), b2 = rng.Uniform(-0.5, 1.2);
    const Vector3d x = (1 - b1 - b2) * v[0] + b1 * v[1] + b2 * v[2];
    const Vector3d d = rng.UnitVector();
    const Vector3d n = TriangleNormal(v[0], v[1], v[2]).normalized();
    if (std::abs(n.dot(d)) < 0.2) continue;
    const Vector3d o = x - rng.Uniform(0.5, 3) * d;
    RayTriangleHit hit;
    ASSERT_TRUE(IntersectRayTrianglePlane(o, d, v[0], v[1], v[2], &hit));
    EXPECT_NEAR(hit.b1, b1, 1e-12);
    EXPECT_NEAR(hit.b2, b2, 1e-12);
    Vector3d g[3];
    HitDistanceVertexGradient(d, v[0], v[1], v[2], hit, g);
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) {
        Vector3d vp[3] = {v[0], v[1], v[2]}, vm[3] = {v[0], v[1], v[2]};
        vp[i][k] += h;
        vm[i][k] -= h;
        RayTriangleHit hp, hm;
        ASSERT_TRUE(IntersectRayTrianglePlane(o, d, vp[0], vp[1], vp[2], &hp));
        ASSERT_TRUE(IntersectRayTrianglePlane(o, d, vm[0], vm[1], vm[2], &hm));
        EXPECT_NEAR(g[i][k], (hp.t - hm.t) / (2 * h), 1e-7 * (g[i].norm() + 1));
      }
    }
    ++checked;
  }
}

// ---------------------------------------------------------------------------------------------
// ClosestPointOnTriangle

// Independent reference: the projection onto the plane when it falls inside, else the nearest
// of the three clamped edge projections.
Vector3d ReferenceClosestPoint(const Vector3d& p, const Vector3d v[3]) {
  const Vector3d n = TriangleNormal(v[0], v[1], v[2]);
  const Vector3d x = p - n * n.dot(p - v[0]) / n.squaredNorm();
  // Signed sub-areas of x against each edge.
  bool inside = true;
  for (int e = 0; e < 3; ++e) {
    if (TriangleNormal(v[e], v[(e + 1) % 3], x).dot(n) < 0) inside = false;
  }
  if (inside) return x;
  Vector3d best = v[0];
  for (int e = 0; e < 3; ++e) {
    const Vector3d a = v[e], b = v[(e + 1) % 3];
    const double s = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    const Vector3d y = a + s * (b - a);
    if ((p - y).norm() < (p - best).norm()) best = y;
  }
  return best;
}

// A point p in the Voronoi region of `feature` of triangle v, at a clear margin from the other
// regions: in-plane offset `out` >= 0.1 beyond the edge / vertex, and height `height` off the
// plane. Returns the expected closest point in *expected.
Vector3d PointInRegion(Rng* rng, const Vector3d v[3], Feature feature, Vector3d* expected) {
  const Vector3d n = TriangleNormal(v[0], v[1], v[2]).normalized();
  const double height = rng->Uniform(0.1, 1.0) * (rng->Uniform(0, 1) < 0.5 ? -1 : 1);
  const double out = rng->Uniform(0.1, 1.0);
  switch (feature) {
    case ClosestPointResult::kFace: {
      const double b1 = rng->Uniform(0.1, 0.8);
      const double b2 = rng->Uniform(0.1, 0.9 - b1);
      *expected = (1 - b1 - b2) * v[0] + b1 * v[1] + b2 * v[2];
      return *expected + height * n;
    }
    case ClosestPointResult::kEdge01:
    case ClosestPointResult::kEdge12:
    case ClosestPointResult::kEdge20: {
      const int i = feature - ClosestPointResult::kEdge01, j = (i + 1) % 3, k = (i + 2) % 3;
      const Vector3d edge = v[j] - v[i];
      Vector3d m = edge.cross(n).normalized();  // in-plane, perpendicular to the edge
      if (m.dot(v[k] - v[i]) > 0) m = -m;       // pointing away from the opposite vertex
      *expected = v[i] + rng->Uniform(0.2, 0.8) * edge;
      return *expected + out * m + height * n;
    }
    default: {
      const int i = feature - ClosestPointResult::kVertex0;
      const Vector3d ea = (v[(i + 1) % 3] - v[i]).normalized();
      const Vector3d eb = (v[(i + 2) % 3] - v[i]).normalized();
      // Minus the bisector of the two edges: negative dot product with both edges, so in the
      // vertex's region (with margin, since angles are at least 15 degrees).
      *expected = v[i];
      return v[i] - out * (ea + eb).normalized() + height * n;
    }
  }
}

void ExpectConsistent(const ClosestPointResult& r, const Vector3d& p, const Vector3d v[3]) {
  EXPECT_NEAR(r.b0 + r.b1 + r.b2, 1, 1e-14);
  EXPECT_GE(r.b0, 0);
  EXPECT_GE(r.b1, 0);
  EXPECT_GE(r.b2, 0);
  EXPECT_NEAR((r.b0 * v[0] + r.b1 * v[1] + r.b2 * v[2] - r.point).norm(), 0, 1e-14);
  EXPECT_NEAR(r.distance, (p - r.point).norm(), 1e-15);
}

TEST(ClosestPointOnTriangleTest, EachFeatureRegion) {
  Rng rng(3);
  const Feature kAll[] = {ClosestPointResult::kFace,    ClosestPointResult::kEdge01,
                          ClosestPointResult::kEdge12,  ClosestPointResult::kEdge20,
                          ClosestPointResult::kVertex0, ClosestPointResult::kVertex1,
                          ClosestPointResult::kVertex2};
  for (int trial = 0; trial < 200; ++trial) {
    Vector3d v[3];
    RandomTriangle(&rng, v);
    for (Feature f : kAll) {
      Vector3d expected;
      const Vector3d p = PointInRegion(&rng, v, f, &expected);
      const ClosestPointResult r = ClosestPointOnTriangle(p, v[0], v[1], v[2]);
      EXPECT_EQ(r.feature, f) << "trial " << trial;
      EXPECT_NEAR((r.point - expected).norm(), 0, 1e-12) << "trial " << trial << " feature " << f;
      EXPECT_NEAR((r.point - ReferenceClosestPoint(p, v)).norm(), 0, 1e-12);
      ExpectConsistent(r, p, v);
      // Barycentrics vanish off the feature, and are exactly one at a vertex.
      const double b[3] = {r.b0, r.b1, r.b2};
      if (f >= ClosestPointResult::kVertex0) {
        EXPECT_EQ(b[f - ClosestPointResult::kVertex0], 1.0);
      } else if (f != ClosestPointResult::kFace) {
        EXPECT_EQ(b[(f - ClosestPointResult::kEdge01 + 2) % 3], 0.0);
      }
    }
  }
}

// Random points anywhere (including in the plane and near region boundaries) against the
// projection-and-clamp reference, and against dense sampling: no sample of the triangle is
// closer than the returned distance.
TEST(ClosestPointOnTriangleTest, MatchesReferenceAndSampling) {
  Rng rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    Vector3d v[3];
    for (int i = 0; i < 3; ++i) v[i] = rng.InCube(1);  // any shape, slivers included
    if (TriangleNormal(v[0], v[1], v[2]).norm() < 1e-3) continue;
    Vector3d p = rng.InCube(2);
    if (trial % 4 == 0) {  // exactly in the plane
      const Vector3d n = TriangleNormal(v[0], v[1], v[2]);
      p -= n * n.dot(p - v[0]) / n.squaredNorm();
    }
    const ClosestPointResult r = ClosestPointOnTriangle(p, v[0], v[1], v[2]);
    ExpectConsistent(r, p, v);
    EXPECT_NEAR(r.distance, (p - ReferenceClosestPoint(p, v)).norm(), 1e-12) << trial;
    const int kSteps = 60;
    double sampled_min = kInf;
    for (int a = 0; a <= kSteps; ++a) {
      for (int b = 0; a + b <= kSteps; ++b) {
        const double b1 = double(a) / kSteps, b2 = double(b) / kSteps;
        const Vector3d x = (1 - b1 - b2) * v[0] + b1 * v[1] + b2 * v[2];
        sampled_min = std::min(sampled_min, (p - x).norm());
      }
    }
    EXPECT_LE(r.distance, sampled_min + 1e-12);
    // Sampling converges to the minimum: within the sample spacing (longest edge / kSteps).
    const double spacing =
        std::max({(v[1] - v[0]).norm(), (v[2] - v[1]).norm(), (v[0] - v[2]).norm()}) / kSteps;
    EXPECT_GE(r.distance, sampled_min - spacing);
  }
}

// The squared distance of the cheap rejection test is the full function's, bit for bit, for
// random triangles (slivers included) and points anywhere, in the plane and on region borders.
TEST(SquaredDistanceToTriangleTest, SquareOfTheClosestPointDistanceExactly) {
  Rng rng(9);
  int tested = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    Vector3d v[3];
    for (int i = 0; i < 3; ++i) v[i] = rng.InCube(1);
    if (IsDegenerateTriangle(v[0], v[1], v[2])) continue;
    Vector3d p = rng.InCube(2);
    if (trial % 4 == 0) {  // exactly in the plane
      const Vector3d n = TriangleNormal(v[0], v[1], v[2]);
      p -= n * n.dot(p - v[0]) / n.squaredNorm();
    } else if (trial % 4 == 1) {  // on a vertex's or an edge's region border
      p = v[trial % 3] + rng.Uniform(0, 1) * (v[(trial + 1) % 3] - v[trial % 3]);
    }
    const double sq = SquaredDistanceToTriangle(p, v[0], v[1], v[2]);
    EXPECT_EQ(std::sqrt(sq), ClosestPointOnTriangle(p, v[0], v[1], v[2]).distance) << trial;
    ++tested;
  }
  EXPECT_GT(tested, 1900);
}

// The bound never rejects a triangle nearer than `best`, at the tightest `best` there is (the
// next double above the true distance), for random triangles — slivers, near-degenerate ones,
// triangles far from the origin — and points in the plane, on it, just off it and far away.
TEST(TriangleDistanceBoundTest, NeverRejectsANearerTriangle) {
  Rng rng(21);
  int tested = 0, rejected_farther = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const Vector3d offset = trial % 5 == 0 ? rng.InCube(100) : Vector3d::Zero();
    Vector3d v[3];
    for (int i = 0; i < 3; ++i) v[i] = offset + rng.InCube(1);
    if (trial % 7 == 0) v[2] = v[0] + rng.Uniform(0, 1) * (v[1] - v[0]) + rng.InCube(1e-6);
    const Vector3d n = TriangleNormal(v[0], v[1], v[2]);
    Vector3d p = offset + rng.InCube(trial % 3 == 0 ? 0.5 : 3);
    if (trial % 4 == 0 && n.squaredNorm() > 0) {  // in the plane, or a hair off it
      p -= n * n.dot(p - v[0]) / n.squaredNorm();
      p += (trial % 8 == 0 ? 1e-9 : 0.0) * n.normalized();
    } else if (trial % 4 == 1) {  // on an edge
      p = v[trial % 3] + rng.Uniform(0, 1) * (v[(trial + 1) % 3] - v[trial % 3]);
    }
    const double d = ClosestPointOnTriangle(p, v[0], v[1], v[2]).distance;
    const TriangleDistanceBound bound(v[0], v[1], v[2]);
    const double just_above = std::nextafter(d, kInf);
    EXPECT_FALSE(bound.CannotBeNearer(p, just_above)) << trial << " d " << d;
    EXPECT_FALSE(bound.CannotBeNearer(p, 1.01 * d + 1e-12)) << trial;
    rejected_farther += bound.CannotBeNearer(p, 0.5 * d);
    ++tested;
  }
  EXPECT_EQ(tested, 20000);
  // And it does reject: most triangles at twice the search's best distance are skipped.
  EXPECT_GT(rejected_farther, tested / 2);
}

// The bound is at least the plane's distance and the bounding sphere's |p − c| − r (each of which
// alone bounds the distance), and √(h² + (w − r)²) off both: it rejects every triangle a little
// (its float storage: 1e-6) beyond them, and none a little nearer.
TEST(TriangleDistanceBoundTest, AtLeastThePlaneAndTheSphereBounds) {
  // A right triangle in z = 0 with centroid (1, 1, 0), farthest from it at b and c (√5).
  const Vector3d a(0, 0, 0), b(3, 0, 0), c(0, 3, 0);
  const TriangleDistanceBound bound(a, b, c);
  EXPECT_EQ(bound.center, Eigen::Vector3f(1, 1, 0));
  EXPECT_NEAR(bound.radius, std::sqrt(5.0), 1e-6);
  EXPECT_GE(bound.radius, std::sqrt(5.0));
  EXPECT_EQ(std::abs(bound.normal.z()), 1.0f);
  EXPECT_LT(bound.plane_slack, 1e-6);  // the float rounding of c and n
  auto expect_bound = [](const TriangleDistanceBound& t, const Vector3d& p, double value) {
    EXPECT_TRUE(t.CannotBeNearer(p, value * (1 - 1e-6))) << p.transpose();
    EXPECT_FALSE(t.CannotBeNearer(p, value * (1 + 1e-6))) << p.transpose();
  };
  expect_bound(bound, Vector3d(0.5, 0.5, 2), 2);  // above the face: the plane's, exact
  const double in_plane = 21 - std::sqrt(5.0);     // in the plane far along x: w − r
  expect_bound(bound, Vector3d(22, 1, 0), in_plane);
  expect_bound(bound, Vector3d(22, 1, 4), std::hypot(4.0, in_plane));  // h = 4, w = 21
  // A sliver (sine 1e-6 at a vertex) keeps its plane: δ is measured, not assumed.
  const TriangleDistanceBound sliver(Vector3d(0, 0, 0), Vector3d(2, 0, 0), Vector3d(1, 1e-6, 0));
  EXPECT_LT(sliver.plane_slack, 1e-6);
  expect_bound(sliver, Vector3d(1, 0, 5), 5);
  // A degenerate triangle (a segment) has none: the sphere's bound only, |p − c| − r.
  const TriangleDistanceBound segment(Vector3d(0, 0, 0), Vector3d(2, 0, 0), Vector3d(1, 0, 0));
  EXPECT_EQ(segment.normal.squaredNorm(), 0);
  const Vector3d above(1, 0, 5);
  expect_bound(segment, above, (above - segment.center.cast<double>()).norm() - segment.radius);
}

TEST(SquaredDistanceToTriangleTest, DegeneracyAsTheClosestPointSeesIt) {
  const Vector3d a(0, 0, 0), b(2, 0, 0), c(-1, 0, 0);
  EXPECT_TRUE(IsDegenerateTriangle(a, b, c));                      // collinear
  EXPECT_TRUE(IsDegenerateTriangle(a, a, b));                      // two vertices coincide
  EXPECT_TRUE(IsDegenerateTriangle(a, b, Vector3d(1, 1e-13, 0)));  // sine 1e-13 < 1e-12
  EXPECT_FALSE(IsDegenerateTriangle(a, b, Vector3d(1, 1e-9, 0)));
  EXPECT_FALSE(IsDegenerateTriangle(a, b, Vector3d(0, 1, 0)));
}

TEST(ClosestPointOnTriangleTest, DegenerateTriangles) {
  // Collinear: the closest point of the segment [(-1,0,0), (2,0,0)].
  const Vector3d a(0, 0, 0), b(2, 0, 0), c(-1, 0, 0);
  ClosestPointResult r = ClosestPointOnTriangle({0.5, 1, 0}, a, b, c);
  EXPECT_NEAR((r.point - Vector3d(0.5, 0, 0)).norm(), 0, 1e-15);
  EXPECT_NEAR(r.distance, 1, 1e-15);
  EXPECT_NEAR(r.b0 + r.b1 + r.b2, 1, 1e-15);
  r = ClosestPointOnTriangle({3, 0, 1}, a, b, c);
  EXPECT_EQ(r.feature, ClosestPointResult::kVertex1);
  EXPECT_NEAR(r.distance, std::sqrt(2.0), 1e-15);
  r = ClosestPointOnTriangle({-2, 1, 0}, a, b, c);
  EXPECT_EQ(r.feature, ClosestPointResult::kVertex2);
  // All three vertices coincide.
  r = ClosestPointOnTriangle({1, 2, 2}, a, a, a);
  EXPECT_NEAR(r.distance, 3, 1e-15);
  EXPECT_NEAR(r.b0 + r.b1 + r.b2, 1, 1e-15);
}

// ---------------------------------------------------------------------------------------------
// ClosestPointDistanceVertexGradient

// Central differences (h = 1e-6) of the distance with respect to each vertex coordinate and each
// coordinate of p, for points at a clear margin inside each feature region; tolerance 1e-7
// absolute (gradients have norm <= 1). The feature must not change under the step.
TEST(ClosestPointDistanceVertexGradientTest, MatchesCentralDifferences) {
  Rng rng(13);
  const double h = 1e-6;
  const Feature kAll[] = {ClosestPointResult::kFace,    ClosestPointResult::kEdge01,
                          ClosestPointResult::kEdge12,  ClosestPointResult::kEdge20,
                          ClosestPointResult::kVertex0, ClosestPointResult::kVertex1,
                          ClosestPointResult::kVertex2};
  for (int trial = 0; trial < 100; ++trial) {
    Vector3d v[3];
    RandomTriangle(&rng, v);
    for (Feature f : kAll) {
      Vector3d expected;
      const Vector3d p = PointInRegion(&rng, v, f, &expected);
      const ClosestPointResult r = ClosestPointOnTriangle(p, v[0], v[1], v[2]);
      ASSERT_EQ(r.feature, f);
      Vector3d g[3];
      ClosestPointDistanceVertexGradient(p, r, g);
      for (int i = 0; i < 3; ++i) {
        for (int k = 0; k < 3; ++k) {
          Vector3d vp[3] = {v[0], v[1], v[2]}, vm[3] = {v[0], v[1], v[2]};
          vp[i][k] += h;
          vm[i][k] -= h;
          const ClosestPointResult rp = ClosestPointOnTriangle(p, vp[0], vp[1], vp[2]);
          const ClosestPointResult rm = ClosestPointOnTriangle(p, vm[0], vm[1], vm[2]);
          ASSERT_EQ(rp.feature, f);
          ASSERT_EQ(rm.feature, f);
          const double fd = (rp.distance - rm.distance) / (2 * h);
          EXPECT_NEAR(g[i][k], fd, 1e-7) << "feature " << f << " vertex " << i << " coord " << k;
        }
      }
      const Vector3d gp = ClosestPointDistancePointGradient(p, r);
      EXPECT_NEAR(gp.norm(), 1, 1e-14);
      // Translation invariance: moving p and all vertices together leaves the distance alone.
      EXPECT_NEAR((gp + g[0] + g[1] + g[2]).norm(), 0, 1e-14);
      for (int k = 0; k < 3; ++k) {
        Vector3d pp = p, pm = p;
        pp[k] += h;
        pm[k] -= h;
        const double fd = (ClosestPointOnTriangle(pp, v[0], v[1], v[2]).distance -
                           ClosestPointOnTriangle(pm, v[0], v[1], v[2]).distance) /
                          (2 * h);
        EXPECT_NEAR(gp[k], fd, 1e-7) << "feature " << f << " p coord " << k;
      }
      // Signed version: the sign scales the gradient, and for the face case ∂q/∂v_i = -b_i n̂
      // with n̂ = sign (p - x*)/|p - x*|.
      for (double sign : {1.0, -1.0}) {
        Vector3d gq[3];
        SignedDistanceVertexGradient(p, r, sign, gq);
        for (int i = 0; i < 3; ++i) EXPECT_EQ((gq[i] - sign * g[i]).norm(), 0);
      }
    }
  }
}

TEST(ClosestPointDistanceVertexGradientTest, ZeroOnTheSurface) {
  const Vector3d v0(0, 0, 0), v1(1, 0, 0), v2(0, 1, 0), p(0.2, 0.3, 0);
  const ClosestPointResult r = ClosestPointOnTriangle(p, v0, v1, v2);
  EXPECT_EQ(r.distance, 0);
  Vector3d g[3];
  ClosestPointDistanceVertexGradient(p, r, g);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(g[i].isZero(0));
  EXPECT_TRUE(ClosestPointDistancePointGradient(p, r).isZero(0));
}

// Within rounding of the plane the face-case direction must still be the normal (a direction
// formed as p - x* from absolute coordinates would be rounding noise at these heights).
TEST(ClosestPointDistanceVertexGradientTest, FaceDirectionExactNearTheSurface) {
  Rng rng(17);
  for (int trial = 0; trial < 100; ++trial) {
    Vector3d v[3];
    RandomTriangle(&rng, v);
    for (int i = 0; i < 3; ++i) v[i] += Vector3d(10, -20, 30);  // coordinates far from zero
    const Vector3d n = TriangleNormal(v[0], v[1], v[2]).normalized();
    const double b1 = rng.Uniform(0.1, 0.8), b2 = rng.Uniform(0.1, 0.9 - b1);
    const double sign = trial % 2 ? 1 : -1;
    const Vector3d p = (1 - b1 - b2) * v[0] + b1 * v[1] + b2 * v[2] + sign * 1e-11 * n;
    const ClosestPointResult r = ClosestPointOnTriangle(p, v[0], v[1], v[2]);
    ASSERT_EQ(r.feature, ClosestPointResult::kFace);
    EXPECT_NEAR(r.distance, 1e-11, 1e-13);
    EXPECT_NEAR((r.direction - sign * n).norm(), 0, 1e-14) << trial;
    Vector3d g[3];
    ClosestPointDistanceVertexGradient(p, r, g);
    EXPECT_NEAR((g[1] + sign * r.b1 * n).norm(), 0, 1e-14);
  }
}

TEST(ClosestPointDistanceVertexGradientTest, AnalyticFaceCase) {
  // p above the unit triangle at height 2: d = 2 - (plane height under p). Raising vertex i by δ
  // raises the plane under p by b_i δ.
  const Vector3d v0(0, 0, 0), v1(1, 0, 0), v2(0, 1, 0), p(0.2, 0.3, 2);
  const ClosestPointResult r = ClosestPointOnTriangle(p, v0, v1, v2);
  ASSERT_EQ(r.feature, ClosestPointResult::kFace);
  Vector3d g[3];
  ClosestPointDistanceVertexGradient(p, r, g);
  EXPECT_NEAR((g[0] - Vector3d(0, 0, -0.5)).norm(), 0, 1e-15);
  EXPECT_NEAR((g[1] - Vector3d(0, 0, -0.2)).norm(), 0, 1e-15);
  EXPECT_NEAR((g[2] - Vector3d(0, 0, -0.3)).norm(), 0, 1e-15);
}

}  // namespace
}  // namespace ivory
