// ivory_prepare's geometry on generated solids with a shared junction, a bare root, a sharp
// apex and a pulp canal (test_solids.h), checked by brute force, independently of the grids.
#include "prepare/tooth_from_solids.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include "data/tooth_geometry.h"
#include "prepare/dentin_modes.h"
#include "prepare/test_solids.h"
#include "tests/test_util.h"

namespace ivory {
namespace {

using namespace test_solids;

class FromSolidsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("prepare");
    ASSERT_TRUE(WriteAsciiStl(*dir_ / "enamel.stl", EnamelSolid()));
    ASSERT_TRUE(WriteAsciiPly(*dir_ / "dentin.ply", DentinSolid()));
    ASSERT_TRUE(WriteAsciiStl(*dir_ / "pulp.stl", PulpSolid()));
    tooth_ = new PreparedTooth;
    std::string error;
    ASSERT_TRUE(PrepareToothFromSolids(*dir_ / "enamel.stl", *dir_ / "dentin.ply",
                                       *dir_ / "pulp.stl", options_, tooth_, &error))
        << error;
  }
  static void TearDownTestSuite() {
    delete tooth_;
    delete dir_;
  }
  static inline TempDir* dir_ = nullptr;
  static inline PreparedTooth* tooth_ = nullptr;
  static inline PrepareOptions options_;
};

TEST_F(FromSolidsTest, OuterSurfaceIsTheBoundaryOfTheUnion) {
  const TriangleMesh& outer = tooth_->outer;
  std::string why;
  EXPECT_TRUE(IsClosedAndConsistentlyOriented(outer, &why)) << why;
  // Every junction triangle was removed: the junction has 2 * kSegments * (kJunctionRings - 1)
  // quad halves and kSegments triangles at the dentin's tip.
  EXPECT_EQ(tooth_->report.junction_face_pairs, kSegments * (2 * (kJunctionRings - 1) + 1));
  const TriangleMesh enamel = EnamelSolid(), dentin = DentinOuterShell();
  EXPECT_EQ(outer.num_triangles(), enamel.num_triangles() + dentin.num_triangles() -
                                       2 * tooth_->report.junction_face_pairs);
  // Volume of the union = the two solids' (STL / PLY store floats: a relative 1e-6).
  const double union_volume = SignedVolume(enamel) + SignedVolume(dentin);
  EXPECT_NEAR(SignedVolume(outer), union_volume, 1e-6 * union_volume);
  // Points on the input's outer faces (the crown of the enamel, the root of the dentin) lie on
  // the outer surface; the junction's do not (they are inside).
  auto sample = [&](const TriangleMesh& m, int t) {
    const Eigen::Vector3i& f = m.triangles[t];
    return (0.2 * m.positions[f[0]] + 0.3 * m.positions[f[1]] + 0.5 * m.positions[f[2]]).eval();
  };
  int on_crown = 0, on_root = 0;
  for (int t = 0; t < enamel.num_triangles(); t += 3) {
    const Eigen::Vector3d p = sample(enamel, t);
    const double to_outer = DistanceToMesh(p, outer);
    const double to_dentin = DistanceToMesh(p, dentin);
    if (to_dentin < 1e-9) continue;  // a junction face
    EXPECT_LT(to_outer, 1e-4) << "enamel face " << t;
    ++on_crown;
  }
  for (int t = 0; t < dentin.num_triangles(); t += 3) {
    const Eigen::Vector3d p = sample(dentin, t);
    if (p.z() > 0) continue;  // the junction
    EXPECT_LT(DistanceToMesh(p, outer), 1e-4) << "dentin face " << t;
    ++on_root;
  }
  EXPECT_GT(on_crown, 100);
  EXPECT_GT(on_root, 100);
}

TEST_F(FromSolidsTest, ClearanceHoldsAtEveryDentinVertexAndTheValidatorAgrees) {
  const TriangleMesh& outer = tooth_->outer;
  const TriangleMesh& core = tooth_->core;
  const TriangleMesh dentin = DentinOuterShell();
  ASSERT_EQ(core.num_vertices(), dentin.num_vertices());  // the canal is gone
  for (int v = 0; v < core.num_vertices(); ++v) {
    ASSERT_GE(DistanceToMesh(core.positions[v], outer), options_.clearance_mm - 1e-9)
        << "vertex " << v << " at " << core.positions[v].transpose();
    ASSERT_TRUE(IsInside(outer, core.positions[v])) << "vertex " << v;
  }
  std::string why;
  EXPECT_TRUE(IsClosedAndConsistentlyOriented(core, &why)) << why;
  EXPECT_TRUE(IsNestedInside(core, outer, &why)) << why;
  EXPECT_GT(SignedVolume(core), 0);
}

// The test tooth is a hard case: a blind offset of the whole dentin along its vertex normals
// by the same distance leaves vertices too close to the outer surface (at the apex).
TEST_F(FromSolidsTest, ABlindNormalOffsetWouldNotKeepTheClearance) {
  const TriangleMesh dentin = DentinOuterShell();
  std::vector<Eigen::Vector3d> normal(dentin.num_vertices(), Eigen::Vector3d::Zero());
  for (const Eigen::Vector3i& t : dentin.triangles) {
    const Eigen::Vector3d n = (dentin.positions[t[1]] - dentin.positions[t[0]])
                                  .cross(dentin.positions[t[2]] - dentin.positions[t[0]]);
    for (int k = 0; k < 3; ++k) normal[t[k]] += n;
  }
  const double offset = options_.clearance_mm * (1 + options_.push_margin);
  std::vector<int> too_close;
  for (int v = 0; v < dentin.num_vertices(); ++v) {
    const Eigen::Vector3d p = dentin.positions[v] - offset * normal[v].normalized();
    if (DistanceToMesh(p, tooth_->outer) < options_.clearance_mm) too_close.push_back(v);
  }
  ASSERT_FALSE(too_close.empty());
  EXPECT_EQ(too_close[0], 0);  // the apex: moved along the axis, it gains sin(23°) of the offset
}

TEST_F(FromSolidsTest, OnlyWhatIsTooCloseMoves) {
  const TriangleMesh& core = tooth_->core;
  const TriangleMesh dentin = DentinOuterShell();
  int far_vertices = 0, moved = 0;
  for (int v = 0; v < core.num_vertices(); ++v) {
    const double before = DistanceToMesh(dentin.positions[v], tooth_->outer);
    const double moved_by = (core.positions[v] - dentin.positions[v]).norm();
    if (moved_by > 1e-5) ++moved;  // beyond the files' float rounding
    // Float rounding of the files: positions agree to 1e-5.
    if (before >= options_.clearance_mm + 1e-5) {
      ++far_vertices;
      EXPECT_LT(moved_by, 1e-5) << "vertex " << v << " was " << before << " mm inside";
    } else {
      // Moved by no more than what the clearance needs (with the margin), at the apex by the
      // cone's 1 / sin(half-angle) of it.
      EXPECT_LE(moved_by, 4 * options_.clearance_mm) << "vertex " << v;
    }
  }
  EXPECT_GT(far_vertices, core.num_vertices() / 4);  // the crown's junction
  EXPECT_EQ(moved, tooth_->report.vertices_moved);
  // The sharp apex moved along the axis, not sideways.
  const Eigen::Vector3d apex = core.positions[0];
  EXPECT_NEAR(apex.x(), 0, 1e-6);
  EXPECT_NEAR(apex.y(), 0, 1e-6);
  EXPECT_GT(apex.z(), -kRootLength + options_.clearance_mm);
}

TEST_F(FromSolidsTest, VolumeAndThicknessChangeNoMoreThanTheClearanceRequires) {
  const PrepareReport& r = tooth_->report;
  const double lost = r.dentin_filled_volume_mm3 - r.dentin_core_volume_mm3;
  EXPECT_GT(lost, 0);
  EXPECT_LE(lost, 1.5 * options_.clearance_mm * r.dentin_area_mm2);
  EXPECT_LE(lost, 1.5 * options_.clearance_mm * (1 + options_.push_margin) * r.moved_area_mm2);
  EXPECT_LE(r.max_thickness_increase_mm, 2 * options_.clearance_mm);
  EXPECT_GE(r.min_thickness_after_mm, options_.clearance_mm);
  EXPECT_NEAR(r.min_thickness_before_mm, 0, 1e-6);  // the bare root
  // The canal: filled, its volume reported.
  EXPECT_EQ(r.dentin_inner_shells, 1);
  const double canal = SignedVolume(PulpSolid());
  EXPECT_NEAR(r.pulp_volume_mm3, canal, 1e-5 * canal);
  EXPECT_NEAR(r.dentin_filled_volume_mm3 - r.dentin_solid_volume_mm3, canal, 1e-5 * canal);
}

TEST_F(FromSolidsTest, ModesMoveTheCrownByTheDistanceAndStayAdmissible) {
  DentinModeOptions mo;
  std::array<TriangleMesh, 3> modes;
  ModeReport report;
  std::string error;
  ASSERT_TRUE(MakeDentinModes(tooth_->outer, tooth_->core, mo, &modes, &report, &error)) << error;
  // The frame: long axis +z toward the crown, the wider crown axis x.
  EXPECT_GT(report.frame.axial.z(), 0.999);
  EXPECT_GT(std::abs(report.frame.mesial.x()), 0.999);
  EXPECT_GT(std::abs(report.frame.buccal.y()), 0.999);
  const TriangleMesh& core = tooth_->core;
  for (int k = 0; k < 3; ++k) {
    // Weight 1 moves the crown by the distance where the enamel leaves room for all three
    // modes at once (this crown: nearly everywhere).
    EXPECT_LE(report.max_displacement_mm[k], mo.distance_mm + 1e-12) << "mode " << k;
    EXPECT_GE(report.max_displacement_mm[k], 0.9 * mo.distance_mm) << "mode " << k;
    ASSERT_EQ(modes[k].triangles, core.triangles);
    double largest = 0;
    for (int v = 0; v < core.num_vertices(); ++v) {
      const Eigen::Vector3d delta = modes[k].positions[v] - core.positions[v];
      largest = std::max(largest, delta.norm());
      if (core.positions[v].z() <= 0) {
        EXPECT_EQ(delta.norm(), 0) << "root vertex " << v;
      }
    }
    EXPECT_NEAR(largest, report.max_displacement_mm[k], 1e-12);
    // Smooth: neighbours move alike (the field varies over millimetres, the edges are ~1 mm).
    for (const Eigen::Vector3i& t : core.triangles) {
      for (int e = 0; e < 3; ++e) {
        const int a = t[e], b = t[(e + 1) % 3];
        const Eigen::Vector3d da = modes[k].positions[a] - core.positions[a];
        const Eigen::Vector3d db = modes[k].positions[b] - core.positions[b];
        EXPECT_LE((da - db).norm(), 0.5 * mo.distance_mm)
            << "mode " << k << " edge " << a << "-" << b;
      }
    }
  }
  // Independently of MakeDentinModes' own check: the corners of [-1, 1]^3 are admissible.
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d c(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1);
    TriangleMesh deformed = core;
    for (int v = 0; v < core.num_vertices(); ++v) {
      for (int k = 0; k < 3; ++k)
        deformed.positions[v] += c[k] * (modes[k].positions[v] - core.positions[v]);
    }
    std::string why;
    EXPECT_TRUE(IsNestedInside(deformed, tooth_->outer, &why)) << c.transpose() << ": " << why;
  }
}

// Rings crowded at the apex, nearer the axis than the clearance: pushed inward they would cross
// it; the folds are collapsed into the tip and the result keeps the clearance everywhere.
TEST(FineApexTest, FoldsAreCollapsedIntoTheTip) {
  const TriangleMesh enamel = EnamelSolid(), dentin = DentinOuterShell(1.8);
  TriangleMesh outer;
  int pairs = 0;
  std::string error;
  ASSERT_TRUE(OuterSurfaceOfUnion(enamel, dentin, 1e-5, &outer, &pairs, &error)) << error;
  PrepareOptions o;
  o.fold_repair_rounds = 0;
  TriangleMesh core;
  PrepareReport report;
  EXPECT_FALSE(InsetDentin(outer, dentin, o, &core, &report, &error));
  EXPECT_NE(error.find("triangles over"), std::string::npos) << error;
  o = PrepareOptions();
  report = PrepareReport();
  ASSERT_TRUE(InsetDentin(outer, dentin, o, &core, &report, &error)) << error;
  EXPECT_GT(report.vertices_merged, 0);
  EXPECT_EQ(core.num_vertices(), dentin.num_vertices() - report.vertices_merged);
  EXPECT_TRUE(IsClosedAndConsistentlyOriented(core, &error)) << error;
  EXPECT_TRUE(FindSelfIntersections(core, 1).empty());
  for (int v = 0; v < core.num_vertices(); ++v) {
    ASSERT_GE(DistanceToMesh(core.positions[v], outer), o.clearance_mm - 1e-9) << v;
  }
  EXPECT_TRUE(IsNestedInside(core, outer, &error)) << error;
}

}  // namespace
}  // namespace ivory
