#include "data/tooth_geometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <utility>
#include <vector>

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

// Extent along axis k (0: x, 2: z) of the cross-section of `mesh` by the plane a = -y = a0,
// from the intersections of its edges with that plane; {lo, hi}, or {+inf, -inf} when the
// plane misses the mesh.
std::pair<double, double> SliceExtent(const TriangleMesh& mesh, double a0, int k) {
  double lo = 1e300, hi = -1e300;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector3d& p = mesh.positions[t[e]];
      const Eigen::Vector3d& q = mesh.positions[t[(e + 1) % 3]];
      const double ap = -p.y() - a0, aq = -q.y() - a0;
      if ((ap < 0) == (aq < 0)) continue;
      const double v = p[k] + (q[k] - p[k]) * (ap / (ap - aq));
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  return {lo, hi};
}
double SliceWidth(const TriangleMesh& mesh, double a0, int k) {
  const auto [lo, hi] = SliceExtent(mesh, a0, k);
  return hi - lo;
}

// The largest z of the cross-section a = a0 of `mesh` on the line x = x0 (the labial outline
// of that section at x0).
double LabialOutlineAt(const TriangleMesh& mesh, double a0, double x0) {
  double best = -1e300;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    std::vector<Eigen::Vector3d> cut;  // where the triangle's edges cross the plane
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector3d& p = mesh.positions[t[e]];
      const Eigen::Vector3d& q = mesh.positions[t[(e + 1) % 3]];
      const double ap = -p.y() - a0, aq = -q.y() - a0;
      if ((ap < 0) != (aq < 0)) cut.push_back(p + (q - p) * (ap / (ap - aq)));
    }
    if (cut.size() != 2) continue;
    const Eigen::Vector3d &c0 = cut[0], &c1 = cut[1];
    if ((c0.x() < x0) == (c1.x() < x0)) continue;
    best = std::max(best, c0.z() + (c1.z() - c0.z()) * ((x0 - c0.x()) / (c1.x() - c0.x())));
  }
  return best;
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
    // The anatomy comes from where the rings go, not from more of them: the default 48 x 48
    // grid, 2 * rings * segments triangles per surface.
    EXPECT_EQ(tooth.enamel.num_triangles(), 2 * 48 * 48);
    EXPECT_EQ(tooth.dentin.num_triangles(), 2 * 48 * 48);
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

TEST(ToothGeometryTest, CrownNarrowsToTheCervicalLineAsWheelerMeasures) {
  for (ToothType type : kAllTypes) {
    SCOPED_TRACE(ToothTypeName(type));
    const ToothShape t = MakeTooth(type);
    const ToothDimensions& d = t.dimensions;
    // Mesio-distal and labio-lingual diameters at the cervical line.
    EXPECT_NEAR(SliceWidth(t.enamel, 0.0, 0), d.cervical_md, 0.08 * d.cervical_md);
    EXPECT_NEAR(SliceWidth(t.enamel, 0.0, 2), d.cervical_ll, 0.08 * d.cervical_ll);
    // The crown is wider than its neck in both views (contact areas, heights of contour), and
    // the root narrows below the neck.
    double md = 0.0, ll = 0.0;
    for (double a = 0.5; a < d.crown_length - 0.5; a += 0.25) {
      md = std::max(md, SliceWidth(t.enamel, a, 0));
      ll = std::max(ll, SliceWidth(t.enamel, a, 2));
    }
    EXPECT_NEAR(md, d.crown_md, 0.06 * d.crown_md);
    EXPECT_GT(md - SliceWidth(t.enamel, 0.0, 0), 0.75 * (d.crown_md - d.cervical_md));
    EXPECT_GT(ll - SliceWidth(t.enamel, 0.0, 2), 0.75 * (d.crown_ll - d.cervical_ll));
    EXPECT_LT(SliceWidth(t.enamel, -3.0, 0), SliceWidth(t.enamel, 0.0, 0));
  }
}

TEST(ToothGeometryTest, IncisorsEndInAThinStraightIncisalEdge) {
  for (ToothType type : {ToothType::kCentralIncisor, ToothType::kLateralIncisor}) {
    SCOPED_TRACE(ToothTypeName(type));
    const ToothShape t = MakeTooth(type);
    const double C = t.dimensions.crown_length, md = t.dimensions.crown_md;
    // A quarter millimetre below the edge the crown is still most of its width wide and well
    // under a millimetre thick: an edge, not a rounded cap.
    EXPECT_GT(SliceWidth(t.enamel, C - 0.25, 0), 0.6 * md);
    EXPECT_LT(SliceWidth(t.enamel, C - 0.25, 2), 0.8);
    // Straight mesio-distally: across the middle 60% of the width the edge stays within
    // 0.3 mm of the crown length (the highest vertex in every 0.5 mm wide strip).
    for (double x = -0.3 * md; x < 0.3 * md; x += 0.5) {
      double top = -1e300;
      for (const Eigen::Vector3d& p : t.enamel.positions) {
        if (p.x() >= x && p.x() < x + 0.5) top = std::max(top, -p.y());
      }
      EXPECT_GT(top, C - 0.3) << "x " << x;
    }
    // The labio-lingual thickness grows away from the edge: thin at 1 mm, a wedge above.
    EXPECT_LT(SliceWidth(t.enamel, C - 1.0, 2), 1.7);
    EXPECT_GT(SliceWidth(t.enamel, C - 3.0, 2), SliceWidth(t.enamel, C - 1.0, 2) + 1.0);
  }
}

TEST(ToothGeometryTest, AnteriorTeethHaveConvexLabialFaceCingulumAndLingualFossa) {
  for (ToothType type :
       {ToothType::kCentralIncisor, ToothType::kLateralIncisor, ToothType::kCanine}) {
    SCOPED_TRACE(ToothTypeName(type));
    const ToothShape t = MakeTooth(type);
    const double C = t.dimensions.crown_length;
    auto labial = [&](double a) { return SliceExtent(t.enamel, a, 2).second; };
    auto lingual = [&](double a) { return SliceExtent(t.enamel, a, 2).first; };
    // The cingulum: the lingual outline bulges beyond the cervical line in the cervical third.
    double a_cingulum = 0.0, z_cingulum = lingual(0.0);
    for (double a = 0.1; a < C / 3; a += 0.1) {
      if (lingual(a) < z_cingulum) z_cingulum = lingual(a), a_cingulum = a;
    }
    EXPECT_LT(z_cingulum, lingual(0.0) - 0.3);
    // From the cingulum to the edge the lingual outline is concave (the lingual fossa): its
    // middle lies labial of the chord.
    const double a_edge = C - 0.6, a_mid = 0.5 * (a_cingulum + a_edge);
    const double chord_lingual = 0.5 * (z_cingulum + lingual(a_edge));
    EXPECT_GT(lingual(a_mid), chord_lingual + 0.2);
    // The labial outline is convex inciso-cervically (its middle bulges past the chord from
    // its cervical height of contour to the edge)...
    double a_contour = 0.0, z_contour = labial(0.0);
    for (double a = 0.1; a < C / 3; a += 0.1) {
      if (labial(a) > z_contour) z_contour = labial(a), a_contour = a;
    }
    const double a_mid_labial = 0.5 * (a_contour + a_edge);
    EXPECT_GT(labial(a_mid_labial), 0.5 * (z_contour + labial(a_edge)) + 0.1);
    // ... and mesio-distally: in the middle third, the labial face half way to the sides lies
    // lingual of its middle and labial of the sides' contact ridge.
    const double a_face = 0.5 * C;
    const double x_side = SliceExtent(t.enamel, a_face, 0).second;
    const double z_centre = LabialOutlineAt(t.enamel, a_face, 0.0);
    const double z_half = LabialOutlineAt(t.enamel, a_face, 0.5 * x_side);
    EXPECT_GT(z_centre, z_half + 0.1);
    EXPECT_GT(z_half, 0.5 * (labial(a_face) + lingual(a_face)));
  }
}

TEST(ToothGeometryTest, CanineEndsInACuspTipWithStraightRidges) {
  const ToothShape t = MakeTooth(ToothType::kCanine);
  const double C = t.dimensions.crown_length;
  // The mesial and distal cusp ridges: the width grows about linearly with the distance
  // below the tip (a rounded cap would be much wider near the tip for its width further up).
  const double w2 = SliceWidth(t.enamel, C - 2.0, 0);
  for (double depth : {0.5, 1.0, 1.5}) {
    SCOPED_TRACE(depth);
    const double w = SliceWidth(t.enamel, C - depth, 0);
    EXPECT_GT(w, 0.75 * w2 * depth / 2.0);
    EXPECT_LT(w, 1.35 * w2 * depth / 2.0);
  }
  // The ridges slope 20-40 degrees from the mesio-distal line, as a canine's do.
  const double slope_deg = std::atan(2.0 / (0.5 * w2)) * 180.0 / M_PI;
  EXPECT_GT(slope_deg, 20.0);
  EXPECT_LT(slope_deg, 50.0);
}

TEST(ToothGeometryTest, PosteriorTeethHaveCuspsAroundAnOcclusalFossa) {
  for (ToothType type : {ToothType::kFirstPremolar, ToothType::kSecondPremolar,
                         ToothType::kFirstMolar, ToothType::kSecondMolar}) {
    SCOPED_TRACE(ToothTypeName(type));
    const ToothShape t = MakeTooth(type);
    const double C = t.dimensions.crown_length;
    const bool molar = type == ToothType::kFirstMolar || type == ToothType::kSecondMolar;
    // The central fossa (the pole, on the axis) lies well below the cusp tips.
    const Eigen::Vector3d fossa = t.enamel.positions.back();
    EXPECT_LT(-fossa.y(), C - 0.8);
    EXPECT_GT(-fossa.y(), C - 2.0);
    // The tallest point of each cusp's quadrant (premolars: buccal and lingual halves; molars:
    // the four quadrants) rises well above the fossa; the buccal cusps are the tallest.
    double tip[2][2] = {{-1e300, -1e300}, {-1e300, -1e300}};  // [buccal][mesial]
    for (const Eigen::Vector3d& p : t.enamel.positions) {
      const int buccal = p.z() > fossa.z() ? 1 : 0, mesial = p.x() > 0 ? 1 : 0;
      tip[buccal][mesial] = std::max(tip[buccal][mesial], -p.y());
    }
    for (int b = 0; b < 2; ++b) {
      for (int m = 0; m < 2; ++m) EXPECT_GT(tip[b][m], -fossa.y() + (b ? 0.8 : 0.5));
    }
    EXPECT_NEAR(std::max(tip[1][0], tip[1][1]), C, 1e-9);
    EXPECT_LT(std::max(tip[0][0], tip[0][1]), C - 0.05);
    // Molars: the buccal groove between the two buccal cusps, half way out, is lower than
    // both cusps.
    if (molar) {
      const double half_z = fossa.z() + 0.5 * SliceExtent(t.enamel, C - 2.0, 2).second;
      double groove = -1e300;
      for (const Eigen::Vector3d& p : t.enamel.positions) {
        if (std::abs(p.x()) < 0.4 && std::abs(p.z() - half_z) < 0.6) {
          groove = std::max(groove, -p.y());
        }
      }
      EXPECT_LT(groove, tip[1][0] - 0.3);
    }
  }
}

TEST(ToothGeometryTest, MeshIsMirrorSymmetricInX) {
  // Needed by the jaw: a tooth of the other side is the mirror image of this one.
  // Every type (the cusps of the posterior teeth too).
  for (ToothType type : kAllTypes) {
    SCOPED_TRACE(ToothTypeName(type));
    const ToothShape t = MakeTooth(type);
    double worst = 0.0;
    for (const Eigen::Vector3d& p : t.enamel.positions) {
      const Eigen::Vector3d m(-p.x(), p.y(), p.z());
      double best = 1e300;
      for (const Eigen::Vector3d& q : t.enamel.positions) best = std::min(best, (q - m).norm());
      worst = std::max(worst, best);
    }
    EXPECT_LT(worst, 1e-9);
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
