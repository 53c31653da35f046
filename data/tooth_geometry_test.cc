#include "data/tooth_geometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "data/mesh.h"

namespace ivory {
namespace {

const ToothType kAllTypes[] = {ToothType::kCentralIncisor, ToothType::kLateralIncisor,
                               ToothType::kCanine,         ToothType::kFirstPremolar,
                               ToothType::kSecondPremolar, ToothType::kFirstMolar,
                               ToothType::kSecondMolar};

// Distance from p to the surface of `mesh` (brute force over its triangles).
double DistanceToMesh(const Eigen::Vector3d& p, const TriangleMesh& mesh) {
  double best = 1e300;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    best = std::min(best, PointTriangleDistance(p, mesh.positions[t[0]], mesh.positions[t[1]],
                                                mesh.positions[t[2]]));
  }
  return best;
}

// Extent along axis k of the vertices whose axial coordinate a = -y lies in [a0, a1].
double ExtentInBand(const TriangleMesh& mesh, int k, double a0, double a1) {
  double lo = 1e300, hi = -1e300;
  for (const Eigen::Vector3d& p : mesh.positions) {
    if (-p.y() < a0 || -p.y() > a1) continue;
    lo = std::min(lo, p[k]);
    hi = std::max(hi, p[k]);
  }
  return hi - lo;
}

TEST(ToothGeometryTest, EverySurfaceIsClosedOrientedWithPositiveVolume) {
  for (ToothType type : kAllTypes) {
    SCOPED_TRACE(ToothTypeName(type));
    const ToothShape tooth = MakeTooth(type);
    std::string why;
    EXPECT_TRUE(IsClosedAndConsistentlyOriented(tooth.enamel, &why)) << why;
    EXPECT_TRUE(IsClosedAndConsistentlyOriented(tooth.dentin, &why)) << why;
    for (const TriangleMesh& m : tooth.modes) {
      EXPECT_TRUE(IsClosedAndConsistentlyOriented(m, &why)) << why;
      EXPECT_GT(SignedVolume(m), 0.0);
    }
    const double ve = SignedVolume(tooth.enamel), vd = SignedVolume(tooth.dentin);
    EXPECT_GT(vd, 0.0);
    EXPECT_LT(vd, ve);
    // A whole maxillary tooth is a few hundred mm^3 (incisors) to ~1.5 cm^3 (molars).
    EXPECT_GT(ve, 200.0);
    EXPECT_LT(ve, 2000.0);
    // Per-vertex UVs in [0, 1).
    ASSERT_EQ(tooth.enamel.uvs.size(), tooth.enamel.positions.size());
    for (const Eigen::Vector2d& uv : tooth.enamel.uvs) {
      EXPECT_GE(uv.x(), 0.0);
      EXPECT_LT(uv.x(), 1.0);
      EXPECT_GE(uv.y(), 0.0);
      EXPECT_LE(uv.y(), 1.0);
    }
  }
}

TEST(ToothGeometryTest, DentinAndEveryModeStrictlyInsideEnamel) {
  for (ToothType type : kAllTypes) {
    SCOPED_TRACE(ToothTypeName(type));
    const ToothShape tooth = MakeTooth(type);
    std::string why;
    EXPECT_TRUE(IsNestedInside(tooth.dentin, tooth.enamel, &why)) << why;
    for (int k = 0; k < 3; ++k) {
      SCOPED_TRACE(DentinModeName(k));
      EXPECT_TRUE(IsNestedInside(tooth.modes[k], tooth.enamel, &why)) << why;
      EXPECT_EQ(tooth.modes[k].num_vertices(), tooth.dentin.num_vertices());
      EXPECT_EQ(tooth.modes[k].triangles, tooth.dentin.triangles);
      // Strictly: a positive clearance everywhere, not just a winding-number inside.
      EXPECT_GT(MeshSeparation(tooth.modes[k], tooth.enamel, 1.0), 0.05);
    }
    EXPECT_GT(MeshSeparation(tooth.dentin, tooth.enamel, 1.0), 0.1);
    // All three modes at once (weight 1 each) too: the blend stays a valid core.
    TriangleMesh all = tooth.dentin;
    for (int v = 0; v < all.num_vertices(); ++v) {
      for (int k = 0; k < 3; ++k) {
        all.positions[v] += tooth.modes[k].positions[v] - tooth.dentin.positions[v];
      }
    }
    EXPECT_TRUE(IsNestedInside(all, tooth.enamel, &why)) << why;
  }
}

TEST(ToothGeometryTest, ModesMoveAlongTheirAxesSmoothlyBySubMillimetre) {
  for (ToothType type : kAllTypes) {
    SCOPED_TRACE(ToothTypeName(type));
    const ToothShape tooth = MakeTooth(type);
    const double C = tooth.dimensions.crown_length;
    for (int k = 0; k < 3; ++k) {
      SCOPED_TRACE(DentinModeName(k));
      double max_move = 0.0;
      for (int v = 0; v < tooth.dentin.num_vertices(); ++v) {
        const Eigen::Vector3d p = tooth.dentin.positions[v];
        const Eigen::Vector3d d = tooth.modes[k].positions[v] - p;
        max_move = std::max(max_move, d.norm());
        // The root and the cervical part of the core stay put.
        if (tooth.dentin_axial[v] < 0.1 * C) {
          EXPECT_LT(d.norm(), 1e-12);
        }
        switch (k) {
          case kBuccalMode:  // labial only
            EXPECT_GE(d.z(), 0.0);
            EXPECT_EQ(d.x(), 0.0);
            EXPECT_EQ(d.y(), 0.0);
            break;
          case kProximalMode:  // mesio-distal widening
            EXPECT_GE(d.x() * p.x(), 0.0);
            EXPECT_EQ(d.y(), 0.0);
            EXPECT_EQ(d.z(), 0.0);
            break;
          case kOcclusalMode:  // toward the edge (-y)
            EXPECT_LE(d.y(), 0.0);
            EXPECT_EQ(d.x(), 0.0);
            EXPECT_EQ(d.z(), 0.0);
            break;
        }
      }
      EXPECT_GT(max_move, 0.3);
      EXPECT_LT(max_move, 0.5 + 1e-9);
      // Smooth: the displacement is Lipschitz over the mesh edges with a constant well below
      // 1 (falloffs of several mm), so no vertex jumps relative to its neighbours.
      double max_ratio = 0.0;
      for (const Eigen::Vector3i& t : tooth.dentin.triangles) {
        for (int e = 0; e < 3; ++e) {
          const int i = t[e], j = t[(e + 1) % 3];
          const Eigen::Vector3d di = tooth.modes[k].positions[i] - tooth.dentin.positions[i];
          const Eigen::Vector3d dj = tooth.modes[k].positions[j] - tooth.dentin.positions[j];
          const double len = (tooth.dentin.positions[i] - tooth.dentin.positions[j]).norm();
          max_ratio = std::max(max_ratio, (di - dj).norm() / len);
        }
      }
      EXPECT_LT(max_ratio, 0.5);
    }
  }
}

TEST(ToothGeometryTest, EnamelThinAtTheCervicalLineThickAtTheIncisalEdge) {
  for (ToothType type : kAllTypes) {
    SCOPED_TRACE(ToothTypeName(type));
    const ToothShape tooth = MakeTooth(type);
    const double C = tooth.dimensions.crown_length;
    // The enamel ring nearest the cervical line (a = 0).
    double ring_a = 1e300;
    for (double a : tooth.enamel_axial) {
      if (std::abs(a) < std::abs(ring_a)) ring_a = a;
    }
    ASSERT_LT(std::abs(ring_a), 0.6);
    double cervical_max = 0.0, cervical_min = 1e300, incisal_min = 1e300;
    int incisal_count = 0;
    for (int v = 0; v < tooth.enamel.num_vertices(); ++v) {
      const double a = tooth.enamel_axial[v];
      const Eigen::Vector3d& p = tooth.enamel.positions[v];
      if (a == ring_a) {
        const double d = DistanceToMesh(p, tooth.dentin);
        cervical_max = std::max(cervical_max, d);
        cervical_min = std::min(cervical_min, d);
      }
      if (a > C - 0.3) {
        incisal_min = std::min(incisal_min, DistanceToMesh(p, tooth.dentin));
        ++incisal_count;
      }
    }
    EXPECT_LT(cervical_max, 0.7);
    EXPECT_GT(cervical_min, 0.15);
    EXPECT_GT(incisal_count, 0);
    EXPECT_GT(incisal_min, 1.2);
  }
}

TEST(ToothGeometryTest, CentralIncisorHasWheelerProportions) {
  const ToothShape t = MakeTooth(ToothType::kCentralIncisor);
  Eigen::Vector3d lo, hi;
  Bounds(t.enamel, &lo, &hi);
  const double crown = -lo.y(), root = hi.y();
  EXPECT_NEAR(crown, 10.75, 0.5);
  EXPECT_NEAR(root, 13.0, 0.5);
  // Mesio-distal width at the incisal third, labio-lingual in the cervical third.
  EXPECT_NEAR(ExtentInBand(t.enamel, 0, crown * 2 / 3, crown * 0.9), 8.5, 0.4);
  EXPECT_NEAR(ExtentInBand(t.enamel, 2, 0.0, crown / 3), 7.0, 0.4);
  EXPECT_NEAR(ExtentInBand(t.enamel, 0, -0.3, 0.3), 7.0, 0.4);  // MD at the cervical line
  // A thin incisal edge: 1 mm below the edge the crown is 1-1.5 mm thick.
  const double edge = ExtentInBand(t.enamel, 2, crown - 1.2, crown - 0.8);
  EXPECT_GT(edge, 1.0);
  EXPECT_LT(edge, 1.7);
  // Root: tapers toward the apex.
  EXPECT_LT(ExtentInBand(t.enamel, 0, -root + 1.0, -root + 2.0),
            0.5 * ExtentInBand(t.enamel, 0, -1.0, 0.0));
}

TEST(ToothGeometryTest, EveryTypeHasItsWheelerSize) {
  for (ToothType type : kAllTypes) {
    SCOPED_TRACE(ToothTypeName(type));
    const ToothShape t = MakeTooth(type);
    const ToothDimensions& d = t.dimensions;
    Eigen::Vector3d lo, hi;
    Bounds(t.enamel, &lo, &hi);
    EXPECT_NEAR(-lo.y(), d.crown_length, 1e-9);
    EXPECT_NEAR(hi.y(), d.root_length, 1e-9);
    EXPECT_NEAR(hi.x() - lo.x(), d.crown_md, 0.1 * d.crown_md);
    EXPECT_NEAR(ExtentInBand(t.enamel, 2, 0.0, d.crown_length / 2), d.crown_ll, 0.1 * d.crown_ll);
  }
  // Molars are wider than premolars, which are wider bucco-lingually than incisors.
  EXPECT_GT(WheelerDimensions(ToothType::kFirstMolar).crown_md,
            WheelerDimensions(ToothType::kFirstPremolar).crown_md);
  EXPECT_GT(WheelerDimensions(ToothType::kFirstPremolar).crown_ll,
            WheelerDimensions(ToothType::kCentralIncisor).crown_ll);
}

TEST(ToothGeometryTest, MeshIsMirrorSymmetricInX) {
  // Needed by the jaw: a tooth of the other side is the mirror image of this one.
  const ToothShape t = MakeTooth(ToothType::kCanine);
  for (const Eigen::Vector3d& p : t.enamel.positions) {
    const Eigen::Vector3d m(-p.x(), p.y(), p.z());
    double best = 1e300;
    for (const Eigen::Vector3d& q : t.enamel.positions) best = std::min(best, (q - m).norm());
    EXPECT_LT(best, 1e-9);
  }
}

TEST(ToothGeometryTest, MonotoneCubicInterpolatesWithoutOvershoot) {
  const MonotoneCubic f({{0, 0}, {1, 1}, {2, 1}, {3, 4}});
  EXPECT_DOUBLE_EQ(f(0), 0);
  EXPECT_DOUBLE_EQ(f(1), 1);
  EXPECT_DOUBLE_EQ(f(2), 1);
  EXPECT_DOUBLE_EQ(f(3), 4);
  EXPECT_DOUBLE_EQ(f(-1), 0);
  EXPECT_DOUBLE_EQ(f(5), 4);
  for (double x = 1; x <= 2; x += 0.01) EXPECT_NEAR(f(x), 1.0, 1e-12);  // flat stays flat
  double prev = f(0);
  for (double x = 0.01; x <= 3; x += 0.01) {
    EXPECT_GE(f(x), prev - 1e-12);
    prev = f(x);
  }
  // C1 at a knot: one-sided difference quotients agree.
  const double h = 1e-6;
  EXPECT_NEAR((f(1) - f(1 - h)) / h, (f(1 + h) - f(1)) / h, 1e-4);
  // A straight line is reproduced exactly.
  const MonotoneCubic g({{0, 1}, {2, 5}, {3, 7}});
  EXPECT_NEAR(g(0.7), 2.4, 1e-12);
  EXPECT_NEAR(g(2.5), 6.0, 1e-12);
}

TEST(ToothGeometryTest, PointTriangleDistanceMatchesSampling) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)),
        c(u(rng), u(rng), u(rng)), p(2 * u(rng), 2 * u(rng), 2 * u(rng));
    double best = 1e300;
    const int n = 300;
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        const Eigen::Vector3d q = a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n);
        best = std::min(best, (p - q).norm());
      }
    }
    const double d = PointTriangleDistance(p, a, b, c);
    EXPECT_LE(d, best + 1e-12);
    EXPECT_GT(d, best - 0.01);  // the sampling grid is ~0.007 fine
  }
}

TEST(ToothGeometryTest, BoxesAndMeshSeparation) {
  const TriangleMesh a = MakeBox({0, 0, 0}, {1, 2, 3});
  std::string why;
  EXPECT_TRUE(IsClosedAndConsistentlyOriented(a, &why)) << why;
  EXPECT_NEAR(SignedVolume(a), 6.0, 1e-12);
  // Translated copies: the separation is the gap between the faces.
  const TriangleMesh b = TransformMesh(a, Eigen::Matrix3d::Identity(), {1.25, 0.5, 0.0});
  EXPECT_NEAR(MeshSeparation(a, b, 10.0), 0.25, 1e-12);
  const TriangleMesh c = TransformMesh(a, Eigen::Matrix3d::Identity(), {1.3, 2.4, 0.0});
  EXPECT_NEAR(MeshSeparation(a, c, 10.0), std::hypot(0.3, 0.4), 1e-12);
  EXPECT_DOUBLE_EQ(MeshSeparation(a, c, 0.1), 0.1);  // capped
}

}  // namespace
}  // namespace ivory
