// The candidate grid's bookkeeping: cell indices and centres, first-insert-wins, the budget and
// Clear. (That its lists give the exact nearest triangle: tests/dentin_query_test.cc.)
#include "render/dentin_candidate_grid.h"

#include <gtest/gtest.h>

#include <random>

#include "render/triangle_geometry.h"

namespace ivory {
namespace {

DentinCandidateGrid::Candidates List(std::vector<int> triangles) {
  DentinCandidateGrid::Candidates c;
  c.bounds.resize(triangles.size());
  c.triangles = std::move(triangles);
  return c;
}

// The half-space bound that Candidate documents: with x the point of T nearest c and
// n = (x − c) / |x − c|, every p has |p − T| ≥ |c − T| − (p − c)·n. (Would fail for a direction
// not through the closest point, e.g. towards the centroid: checked below.)
TEST(DentinCandidateGridTest, TheHalfSpaceOfTheClosestPointBoundsEveryPointsDistance) {
  std::mt19937_64 rng(17);
  std::normal_distribution<double> n(0.0, 1.0);
  const auto random = [&](double scale) -> Eigen::Vector3d {
    return Eigen::Vector3d(n(rng), n(rng), n(rng)) * scale;
  };
  int tight = 0, centroid_violations = 0;
  for (int t = 0; t < 2000; ++t) {
    const Eigen::Vector3d v0 = random(1), v1 = v0 + random(0.3), v2 = v0 + random(0.3);
    const Eigen::Vector3d c = random(1.5);
    const ClosestPointResult from_c = ClosestPointOnTriangle(c, v0, v1, v2);
    const Eigen::Vector3d dir = (from_c.point - c).normalized();
    const Eigen::Vector3d to_centroid = ((v0 + v1 + v2) / 3 - c).normalized();
    for (int k = 0; k < 20; ++k) {
      const Eigen::Vector3d p = c + random(0.4);
      const double distance = ClosestPointOnTriangle(p, v0, v1, v2).distance;
      const double bound = from_c.distance - (p - c).dot(dir);
      ASSERT_GE(distance, bound - 1e-12) << "triangle " << t << ", point " << k;
      tight += bound > distance - 1e-3;
      centroid_violations += from_c.distance - (p - c).dot(to_centroid) > distance + 1e-9;
    }
  }
  // Of 40,000 points: ~1,000 within 1e-3 of the distance (not a trivial bound).
  EXPECT_GT(tight, 500) << centroid_violations;
  EXPECT_GT(centroid_violations, 100);  // and the direction matters
}

TEST(DentinCandidateGridTest, EveryPointOfACellIsWithinTheHalfDiagonalOfItsCentre) {
  const Eigen::AlignedBox3d box(Eigen::Vector3d(-3, 1, 10), Eigen::Vector3d(4, 2.5, 19));
  const DentinCandidateGrid grid(box, 0.37, 1000);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  double farthest = 0;
  for (int i = 0; i < 100000; ++i) {
    const Eigen::Vector3d t(u(rng), u(rng), u(rng));
    const Eigen::Vector3d p = box.min() + t.cwiseProduct(box.sizes());
    const int64_t cell = grid.CellIndex(p);
    ASSERT_GE(cell, 0) << p.transpose();
    const double d = (p - grid.CellCentre(cell)).norm();
    ASSERT_LE(d, grid.half_diagonal()) << p.transpose();
    farthest = std::max(farthest, d);
  }
  // The bound is not loose either: corners reach it within a few percent.
  EXPECT_GT(farthest, 0.9 * grid.half_diagonal());
  EXPECT_EQ(grid.CellIndex(Eigen::Vector3d(-3.01, 2, 12)), -1);
  EXPECT_EQ(grid.CellIndex(Eigen::Vector3d(0, 2.9, 12)), -1);  // 5 cells: y < 2.85
  EXPECT_EQ(grid.CellIndex(Eigen::Vector3d(0, 2, std::nan(""))), -1);
}

TEST(DentinCandidateGridTest, FirstInsertWinsAndTheBudgetIsKept) {
  const Eigen::AlignedBox3d box(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(10));
  DentinCandidateGrid grid(box, 1.0, 5);
  const int64_t a = grid.CellIndex(Eigen::Vector3d(0.5, 0.5, 0.5));
  const int64_t b = grid.CellIndex(Eigen::Vector3d(9.5, 9.5, 9.5));  // another brick
  EXPECT_EQ(grid.Find(a), nullptr);
  DentinCandidateGrid::Candidates first = List({3, 1});
  const DentinCandidateGrid::Candidates* stored = grid.Insert(a, &first);
  ASSERT_NE(stored, nullptr);
  EXPECT_EQ(stored->triangles, std::vector<int>({3, 1}));
  EXPECT_EQ(grid.Find(a), stored);
  DentinCandidateGrid::Candidates second = List({7});
  EXPECT_EQ(grid.Insert(a, &second), stored);  // the cell keeps the first list
  EXPECT_EQ(grid.stored_entries(), 2);
  // Four more entries would pass the budget of five: nothing is stored, the list is kept.
  DentinCandidateGrid::Candidates big = List({1, 2, 3, 4});
  EXPECT_EQ(grid.Insert(b, &big), nullptr);
  EXPECT_EQ(big.triangles.size(), 4u);
  EXPECT_EQ(grid.Find(b), nullptr);
  DentinCandidateGrid::Candidates empty;  // a far cell: stored, costs nothing
  ASSERT_NE(grid.Insert(b, &empty), nullptr);
  EXPECT_TRUE(grid.Find(b)->triangles.empty());
  grid.Clear();
  EXPECT_EQ(grid.Find(a), nullptr);
  EXPECT_EQ(grid.Find(b), nullptr);
  EXPECT_EQ(grid.stored_entries(), 0);
}

}  // namespace
}  // namespace ivory
