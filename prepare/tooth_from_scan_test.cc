// ivory_prepare's scan path on ivory_synth's own teeth (test_scan.h): the dentin thrown away,
// the crown cut open at a tilted gum line, moved and mildly stretched. The alignment recovers
// the transform; the dentin carried in from the template keeps the clearance at every vertex,
// passes the validator's nesting test and lies within 0.3 mm of the thrown-away one.
#include "prepare/tooth_from_scan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <map>

#include "prepare/solid_check.h"
#include "prepare/test_scan.h"
#include "prepare/test_solids.h"
#include "tests/test_util.h"

namespace ivory {
namespace {

using test_scan::KnownTransform;
using test_scan::MakeTestScan;
using test_solids::DistanceToMesh;
using test_scan::TestScan;

constexpr double kCutAxial = 0.5;  // mm above the cervical line

struct Prepared {
  TestScan truth;
  ScannedTooth tooth;
  ScanOptions options;
  bool ok = false;
  std::string error;
};

// One preparation per scanned tooth and template type, shared by the tests.
const Prepared& PrepareScan(ToothType type, ToothType template_type) {
  static auto* cache = new std::map<std::pair<ToothType, ToothType>, Prepared>;
  auto it = cache->find({type, template_type});
  if (it != cache->end()) return it->second;
  Prepared& p = (*cache)[{type, template_type}];
  p.truth = MakeTestScan(type, kCutAxial, KnownTransform());
  const TempDir dir("prepare-scan");
  const std::string path = dir / "scan.stl";
  EXPECT_TRUE(test_solids::WriteBinaryStl(path, p.truth.open_scan));
  p.options.close_holes = true;
  p.ok = PrepareToothFromScan(path, template_type, p.options, &p.tooth, &p.error);
  return p;
}
const Prepared& PrepareScan(ToothType type) { return PrepareScan(type, type); }

// The symmetric surface distance between the recovered dentin and the thrown-away one, over
// the part of the crown the scan shows: vertices of either more than 0.5 mm above the plane
// the dentin was cut at (the cut's flat cap has no counterpart in the full dentin, nor has
// its root in a crown scan). Brute force, independent of the grids. Sorted.
std::vector<double> DentinDistances(const Prepared& p) {
  const ScanReport& s = p.tooth.scan;
  EXPECT_GT(s.cut_normal.norm(), 0.5);
  auto compared = [&](const Eigen::Vector3d& x) {
    return s.cut_normal.dot(x) < s.cut_offset - 0.5;
  };
  std::vector<double> d;
  int truth_compared = 0, truth_crown = 0;
  for (int v = 0; v < p.truth.dentin.num_vertices(); ++v) {
    const Eigen::Vector3d& x = p.truth.dentin.positions[v];
    // Everything well above the gum line is compared (the region is not an empty one).
    if (p.truth.dentin_axial[v] > kCutAxial + 1.5) ++truth_crown;
    if (!compared(x)) continue;
    if (p.truth.dentin_axial[v] > kCutAxial + 1.5) ++truth_compared;
    d.push_back(DistanceToMesh(x, p.tooth.core));
  }
  EXPECT_EQ(truth_compared, truth_crown);
  EXPECT_GT(truth_crown, 300);
  for (const Eigen::Vector3d& x : p.tooth.core.positions) {
    if (compared(x)) d.push_back(DistanceToMesh(x, p.truth.dentin));
  }
  std::sort(d.begin(), d.end());
  return d;
}

double Mean(const std::vector<double>& d) {
  double sum = 0;
  for (double x : d) sum += x;
  return sum / d.size();
}
double Percentile95(const std::vector<double>& d) { return d[size_t(0.95 * (d.size() - 1))]; }

TEST(TemplateAlignmentTest, RecoversAKnownTransform) {
  const Prepared& p = PrepareScan(ToothType::kCentralIncisor);
  ASSERT_TRUE(p.ok) << p.error;
  const TemplateAlignment& a = p.tooth.scan.alignment;
  const KnownTransform k;
  // The scan is the template's tooth at another tessellation: the residual is the chords'.
  EXPECT_LT(a.rms_mm, 0.03);
  EXPECT_GT(a.template_pairs, 1000);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(a.scale[i] / k.scale[i], 1.0, 0.02) << "axis " << i << ": " << a.scale.transpose();
  }
  const double angle = Eigen::AngleAxisd(a.rotation * k.rotation.transpose()).angle();
  EXPECT_LT(angle, 0.5 * M_PI / 180) << angle * 180 / M_PI << " degrees";
  // Where it matters, on the crown: template points land where the known transform puts them.
  const ToothShape shape = MakeTooth(ToothType::kCentralIncisor);
  double worst = 0;
  for (int v = 0; v < shape.enamel.num_vertices(); ++v) {
    if (shape.enamel_axial[v] < kCutAxial) continue;
    worst = std::max(
        worst, (a.Apply(shape.enamel.positions[v]) - k.Apply(shape.enamel.positions[v])).norm());
  }
  EXPECT_LT(worst, 0.1);
  std::printf(
      "alignment: RMS %.4f mm, scales %.4f %.4f %.4f (true %.2f %.2f %.2f), rotation "
      "off by %.3f deg, crown points off by at most %.4f mm, %d iterations\n",
      a.rms_mm, a.scale.x(), a.scale.y(), a.scale.z(), k.scale.x(), k.scale.y(), k.scale.z(),
      angle * 180 / M_PI, worst, a.iterations);
}

// Turned far (150 degrees about an oblique axis) and stretched the other way: the initial
// orientations from the principal axes, not a small-angle start, find it.
TEST(TemplateAlignmentTest, RecoversALargeRotation) {
  KnownTransform k;
  k.rotation = Eigen::AngleAxisd(150 * M_PI / 180, Eigen::Vector3d(-1, 0.5, 2).normalized())
                   .toRotationMatrix();
  k.scale = Eigen::Vector3d(0.94, 1.05, 0.97);
  k.translation = Eigen::Vector3d(-20, 3, 11);
  const TestScan truth = MakeTestScan(ToothType::kFirstPremolar, kCutAxial, k);
  const TempDir dir("prepare-scan");
  const std::string path = dir / "scan.stl";
  ASSERT_TRUE(test_solids::WriteBinaryStl(path, truth.open_scan));
  ScanOptions options;
  options.close_holes = true;
  ScannedTooth tooth;
  std::string error;
  ASSERT_TRUE(PrepareToothFromScan(path, ToothType::kFirstPremolar, options, &tooth, &error))
      << error;
  const TemplateAlignment& a = tooth.scan.alignment;
  EXPECT_LT(a.rms_mm, 0.03);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(a.scale[i] / k.scale[i], 1.0, 0.02) << "axis " << i << ": " << a.scale.transpose();
  }
  const double angle = Eigen::AngleAxisd(a.rotation * k.rotation.transpose()).angle();
  EXPECT_LT(angle, 0.5 * M_PI / 180) << angle * 180 / M_PI << " degrees";
  std::printf("150 degrees: RMS %.4f mm, scales %.4f %.4f %.4f, rotation off by %.3f deg\n",
              a.rms_mm, a.scale.x(), a.scale.y(), a.scale.z(), angle * 180 / M_PI);
}

class ScanToothTest : public ::testing::TestWithParam<ToothType> {};

TEST_P(ScanToothTest, DentinKeepsTheClearanceAndTheValidatorAccepts) {
  const Prepared& p = PrepareScan(GetParam());
  ASSERT_TRUE(p.ok) << p.error;
  const TriangleMesh& outer = p.tooth.outer;
  const TriangleMesh& core = p.tooth.core;
  std::string why;
  EXPECT_TRUE(IsClosedAndConsistentlyOriented(outer, &why)) << why;
  EXPECT_TRUE(IsClosedAndConsistentlyOriented(core, &why)) << why;
  EXPECT_TRUE(FindSelfIntersections(core, 1).empty());
  EXPECT_EQ(p.tooth.scan.holes_closed, 1);
  const double clearance = p.options.prepare.clearance_mm;
  for (int v = 0; v < core.num_vertices(); ++v) {
    ASSERT_GE(DistanceToMesh(core.positions[v], outer), clearance - 1e-9)
        << "vertex " << v << " at " << core.positions[v].transpose();
    ASSERT_TRUE(IsInside(outer, core.positions[v])) << "vertex " << v;
  }
  EXPECT_TRUE(IsNestedInside(core, outer, &why)) << why;
}

// A clearance larger than the template's enamel over the cervical third (0.35-0.6 mm): the
// push must move the dentin there, and the clearance still holds at every vertex. (From 0.6
// mm on, the push turns triangles over where the cut's cap meets the side, and says so.)
TEST(ScanClearanceTest, AWideClearanceIsKeptByPushingTheDentin) {
  const TestScan truth = MakeTestScan(ToothType::kCanine, kCutAxial, KnownTransform());
  const TempDir dir("prepare-scan");
  const std::string path = dir / "scan.obj";
  std::string error;
  ASSERT_TRUE(WriteObj(path, truth.open_scan, &error)) << error;
  ScanOptions options;
  options.close_holes = true;
  options.prepare.clearance_mm = 0.55;
  ScannedTooth tooth;
  ASSERT_TRUE(PrepareToothFromScan(path, ToothType::kCanine, options, &tooth, &error)) << error;
  EXPECT_GT(tooth.inset.vertices_moved, 20);
  std::printf("clearance 0.55 mm: %d of %d dentin vertices moved, max %.3f mm\n",
              tooth.inset.vertices_moved, tooth.inset.dentin_vertices,
              tooth.inset.max_displacement_mm);
  for (int v = 0; v < tooth.core.num_vertices(); ++v) {
    ASSERT_GE(DistanceToMesh(tooth.core.positions[v], tooth.outer), 0.55 - 1e-9) << "vertex " << v;
  }
  std::string why;
  EXPECT_TRUE(IsNestedInside(tooth.core, tooth.outer, &why)) << why;
}

// The brief's 0.3 mm is held by the maximum of DentinDistances, the strictest of the usual
// measures (a mean or a 95th percentile would let a local error of the carried dentin
// through); mean and 95th percentile printed.
TEST_P(ScanToothTest, DentinIsWithinAThirdOfAMillimetreOfTheThrownAwayOne) {
  const Prepared& p = PrepareScan(GetParam());
  ASSERT_TRUE(p.ok) << p.error;
  const std::vector<double> d = DentinDistances(p);
  ASSERT_FALSE(d.empty());
  std::printf(
      "%s: dentin vs the thrown-away one over %zu vertices: mean %.4f, 95th percentile "
      "%.4f, max %.4f mm; alignment RMS %.4f mm\n",
      ToothTypeName(GetParam()), d.size(), Mean(d), Percentile95(d), d.back(),
      p.tooth.scan.alignment.rms_mm);
  EXPECT_LE(d.back(), 0.3);
}

INSTANTIATE_TEST_SUITE_P(Types, ScanToothTest,
                         ::testing::Values(ToothType::kCentralIncisor, ToothType::kFirstMolar),
                         [](const auto& info) { return std::string(ToothTypeName(info.param)); });

// A scan of another tooth than the template (the lateral incisor under the central incisor's
// template, the second premolar and molar under the first's): the dentin is the template's,
// scaled, not the tooth's, so it is off by how much the teeth differ; still valid, and most
// of it (95th percentile) within 0.3 mm, the mean within 0.15 mm.
class OtherToothTest : public ::testing::TestWithParam<std::pair<ToothType, ToothType>> {};

TEST_P(OtherToothTest, GetsTheTemplatesDentinValidAndClose) {
  const Prepared& p = PrepareScan(GetParam().first, GetParam().second);
  ASSERT_TRUE(p.ok) << p.error;
  std::string why;
  EXPECT_TRUE(IsNestedInside(p.tooth.core, p.tooth.outer, &why)) << why;
  const std::vector<double> d = DentinDistances(p);
  ASSERT_FALSE(d.empty());
  const TemplateAlignment& a = p.tooth.scan.alignment;
  std::printf(
      "%s scan, %s template: RMS %.4f mm, scales %.3f %.3f %.3f; dentin vs the thrown-away "
      "one: mean %.4f, 95th percentile %.4f, max %.4f mm\n",
      ToothTypeName(GetParam().first), ToothTypeName(GetParam().second), a.rms_mm, a.scale.x(),
      a.scale.y(), a.scale.z(), Mean(d), Percentile95(d), d.back());
  EXPECT_LT(a.rms_mm, 0.1);
  EXPECT_LE(Mean(d), 0.15);
  EXPECT_LE(Percentile95(d), 0.3);
}

INSTANTIATE_TEST_SUITE_P(
    Pairs, OtherToothTest,
    ::testing::Values(std::make_pair(ToothType::kLateralIncisor, ToothType::kCentralIncisor),
                      std::make_pair(ToothType::kSecondPremolar, ToothType::kFirstPremolar),
                      std::make_pair(ToothType::kSecondMolar, ToothType::kFirstMolar)),
    [](const auto& info) { return std::string(ToothTypeName(info.param.first)); });

TEST(ScanInputTest, AnOpenScanWithoutCloseHolesIsRefusedNamingTheOpening) {
  const TestScan scan = MakeTestScan(ToothType::kCanine, kCutAxial, KnownTransform());
  const TempDir dir("prepare-scan");
  const std::string path = dir / "open_crown.ply";
  ASSERT_TRUE(test_solids::WriteAsciiPly(path, scan.open_scan));
  const int open = CountBadEdges(scan.open_scan).open;
  ASSERT_GT(open, 0);
  ScannedTooth tooth;
  std::string error;
  EXPECT_FALSE(PrepareToothFromScan(path, ToothType::kCanine, ScanOptions(), &tooth, &error));
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_NE(error.find("not closed: " + std::to_string(open) + " open edges"), std::string::npos)
      << error;
  EXPECT_NE(error.find("--close_holes"), std::string::npos) << error;
}

TEST(CloseHolesTest, EachOpeningGetsAFanAndTheScanIsASolid) {
  const TestScan scan = MakeTestScan(ToothType::kFirstPremolar, kCutAxial, KnownTransform());
  TriangleMesh closed = scan.open_scan;
  // A second opening: one triangle of the crown removed.
  closed.triangles.erase(closed.triangles.begin() + closed.num_triangles() / 2);
  std::vector<std::vector<int>> loops;
  std::string error;
  ASSERT_TRUE(CloseHoles(&closed, &loops, &error)) << error;
  ASSERT_EQ(loops.size(), 2u);
  EXPECT_EQ(closed.num_vertices(), scan.open_scan.num_vertices() + 2);
  EXPECT_EQ(CheckSolid("closed", closed), "");  // closed, outward, not self-intersecting
}

TEST(CutBelowPlaneTest, KeepsTheSideBelowAndCapsIt) {
  // A box cut through its middle, and a tooth's dentin cut obliquely through vertices.
  TriangleMesh kept;
  std::string error;
  ASSERT_TRUE(CutBelowPlane(MakeBox(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(2)),
                            Eigen::Vector3d::UnitZ(), 0.7, &kept, &error))
      << error;
  EXPECT_NEAR(SignedVolume(kept), 4 * 0.7, 1e-12);
  const TriangleMesh dentin = MakeTooth(ToothType::kCanine).dentin;
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, -1, 0.3).normalized();
  const double offset = n.dot(dentin.positions[dentin.num_vertices() / 2 + 5]);  // a vertex
  ASSERT_TRUE(CutBelowPlane(dentin, n, offset, &kept, &error)) << error;
  EXPECT_EQ(CheckSolid("cut", kept), "");
  for (const Eigen::Vector3d& p : kept.positions) EXPECT_LE(n.dot(p), offset + 1e-9);
  EXPECT_LT(SignedVolume(kept), SignedVolume(dentin));
  EXPECT_GT(SignedVolume(kept), 0.2 * SignedVolume(dentin));
}

}  // namespace
}  // namespace ivory
