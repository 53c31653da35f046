// What CheckSolid and PrepareToothFromSolids say about bad solids: each problem is named.
#include "prepare/solid_check.h"

#include <gtest/gtest.h>

#include "data/tooth_geometry.h"
#include "prepare/test_solids.h"
#include "prepare/tooth_from_solids.h"
#include "tests/test_util.h"

namespace ivory {
namespace {

using namespace test_solids;

TriangleMesh Scaled(TriangleMesh m, double s) {
  for (Eigen::Vector3d& p : m.positions) p *= s;
  return m;
}

TEST(SolidCheckTest, AcceptsTheTestSolids) {
  EXPECT_EQ(CheckSolid("enamel.stl", EnamelSolid()), "");
  EXPECT_EQ(CheckSolid("dentin.stl", DentinSolid()), "");
  EXPECT_EQ(CheckSolid("pulp.stl", PulpSolid()), "");
}

TEST(SolidCheckTest, NamesEachProblem) {
  EXPECT_EQ(CheckSolid("e.stl", TriangleMesh()), "e.stl: empty: the mesh has no triangles");

  TriangleMesh open = EnamelSolid();
  open.triangles.resize(open.triangles.size() - 2);  // two triangles of the crown's tip
  const std::string not_closed = CheckSolid("e.stl", open);
  EXPECT_NE(not_closed.find("e.stl: not closed: 4 open edges"), std::string::npos) << not_closed;

  TriangleMesh inverted = EnamelSolid();
  for (Eigen::Vector3i& t : inverted.triangles) std::swap(t[1], t[2]);
  EXPECT_NE(CheckSolid("e.stl", inverted).find("e.stl: inverted"), std::string::npos);

  TriangleMesh flipped = EnamelSolid();
  std::swap(flipped.triangles[5][1], flipped.triangles[5][2]);
  EXPECT_NE(CheckSolid("e.stl", flipped).find("inconsistently oriented: 3 edges"),
            std::string::npos);

  const std::string metres = CheckSolid("e.stl", Scaled(EnamelSolid(), 0.001));
  EXPECT_NE(metres.find("e.stl: units"), std::string::npos) << metres;
  EXPECT_NE(metres.find("metres: scale by 1000 (--scale=1000)"), std::string::npos) << metres;
  const std::string micrometres = CheckSolid("e.stl", Scaled(EnamelSolid(), 1000));
  EXPECT_NE(micrometres.find("micrometres: scale by 0.001"), std::string::npos) << micrometres;
  EXPECT_EQ(CheckSolid("e.stl", Scaled(EnamelSolid(), 20)).find("looks like"), std::string::npos);

  // Two overlapping boxes in one file: closed, outward, but the surfaces cross.
  TriangleMesh boxes = MakeBox(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(10, 10, 10));
  const TriangleMesh second =
      MakeBox(Eigen::Vector3d(5.1, 4.3, 3.7), Eigen::Vector3d(15.2, 13.9, 12.6));
  const int base = boxes.num_vertices();
  boxes.positions.insert(boxes.positions.end(), second.positions.begin(), second.positions.end());
  for (const Eigen::Vector3i& t : second.triangles) {
    boxes.triangles.push_back(t + Eigen::Vector3i::Constant(base));
  }
  const std::string crossing = CheckSolid("b.stl", Scaled(boxes, 1.0));
  EXPECT_NE(crossing.find("b.stl: self-intersecting: triangles"), std::string::npos) << crossing;
  EXPECT_TRUE(FindSelfIntersections(MakeBox(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(10, 10, 10)))
                  .empty());
}

TEST(SolidCheckTest, DentinCavityIsAnInnerShell) {
  const std::vector<TriangleMesh> shells = ConnectedShells(DentinSolid());
  ASSERT_EQ(shells.size(), 2u);
  EXPECT_EQ(shells[0].num_vertices(), DentinOuterShell().num_vertices());
  EXPECT_NEAR(SignedVolume(shells[1]), -SignedVolume(PulpSolid()), 1e-9);
}

TEST(SolidCheckTest, SolidsThatDoNotShareTheJunctionAreRejected) {
  TriangleMesh outer;
  int pairs = 0;
  std::string error;
  TriangleMesh shifted = DentinOuterShell();
  for (Eigen::Vector3d& p : shifted.positions) p.z() += 0.01;
  EXPECT_FALSE(OuterSurfaceOfUnion(EnamelSolid(), shifted, 1e-5, &outer, &pairs, &error));
  EXPECT_NE(error.find("share no face"), std::string::npos) << error;
  // Half the junction's vertices moved: what remains of the junction does not close.
  TriangleMesh half = DentinOuterShell();
  for (Eigen::Vector3d& p : half.positions) {
    if (p.z() > 3 && p.x() > 0) p *= 0.999;
  }
  EXPECT_FALSE(OuterSurfaceOfUnion(EnamelSolid(), half, 1e-5, &outer, &pairs, &error));
  EXPECT_NE(error.find("2 separate shells after removing"), std::string::npos) << error;
}

TEST(SolidCheckTest, DentinThinnerThanTwiceTheClearanceIsReported) {
  TempDir dir("prepare-thin");
  ASSERT_TRUE(WriteAsciiStl(dir / "e.stl", EnamelSolid()));
  ASSERT_TRUE(WriteAsciiStl(dir / "d.stl", DentinOuterShell()));
  PrepareOptions o;
  o.clearance_mm = 2.0;  // more than the root's half-thickness near the apex
  o.fold_repair_rounds = 2;
  PreparedTooth tooth;
  std::string error;
  EXPECT_FALSE(PrepareToothFromSolids(dir / "e.stl", dir / "d.stl", "", o, &tooth, &error));
  EXPECT_NE(error.find(dir / "d.stl"), std::string::npos) << error;
  EXPECT_NE(error.find("thin"), std::string::npos) << error;
}

}  // namespace
}  // namespace ivory
