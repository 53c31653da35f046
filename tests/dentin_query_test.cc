// The sigmoid blend's closest-point query (EmbreeScene::ClosestDentinPoint) against brute force
// over every dentin triangle: the callback's cheap rejections (the per-triangle distance bounds,
// then the squared distance) must never drop the nearest triangle, at the rest shape and after
// the blend shape moves the dentin (the bounds move with it).
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <thread>

#include "render/embree_scene.h"
#include "render/triangle_geometry.h"
#include "tests/test_scenes.h"

namespace ivory {
namespace {

using testing::MakeMedium;
using testing::MakeSphereTooth;
using testing::StretchModes;

struct BruteForce {
  double distance = std::numeric_limits<double>::infinity();
  int triangle = -1;
};

BruteForce NearestTriangle(const TriangleMesh& mesh, const std::vector<Eigen::Vector3d>& pos,
                           const Eigen::Vector3d& p) {
  BruteForce best;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& f = mesh.triangles[t];
    const double d = ClosestPointOnTriangle(p, pos[f[0]], pos[f[1]], pos[f[2]]).distance;
    if (d < best.distance) best = {d, static_cast<int>(t)};
  }
  return best;
}

// Points within and beyond the query radius of the dentin sphere (r 2, enamel r 4), at the rest
// shape and at two blend-shape weights; the query's distance must be the brute-force minimum.
// Embree culls nodes in float, so a triangle nearer by less than ~1e-7 mm may be passed over
// (the distance then differs by that much); any rejection of a truly nearer triangle by the
// squared-distance test would show as a difference of the triangles' spacing (~0.1 mm).
TEST(DentinClosestPointTest, MatchesBruteForceAtAnyWeights) {
  Scene scene;
  scene.teeth.push_back(MakeSphereTooth(4, 2, MakeMedium(Rgb::Ones(), Rgb::Ones()),
                                        MakeMedium(Rgb::Ones(), Rgb::Ones()), 4));
  scene.teeth[0].dentin_modes = StretchModes(scene.teeth[0].dentin_mesh, 0.3);
  EmbreeScene embree(scene);
  const TriangleMesh& mesh = scene.teeth[0].dentin_mesh;
  const DentinBlendShape& shape = embree.blend_shape(0);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  const double radius = 2.0;
  int found = 0, compared = 0;
  for (const Eigen::Vector3d& weights :
       {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.8, -0.5, 0.3), Eigen::Vector3d(-1, 1, 1)}) {
    embree.SetDentinWeights(0, weights);
    std::vector<Eigen::Vector3d> pos = mesh.positions;
    shape.Deform(weights, &pos);
    for (int i = 0; i < 400; ++i) {
      const Eigen::Vector3d p(u(rng), u(rng), u(rng));
      const BruteForce expected = NearestTriangle(mesh, pos, p);
      DentinClosestPoint c;
      const bool hit = embree.ClosestDentinPoint(0, p, radius, &c);
      ++compared;
      if (expected.distance < radius - 1e-6) {
        ASSERT_TRUE(hit) << "point " << p.transpose() << " weights " << weights.transpose();
        ++found;
        EXPECT_NEAR(c.distance, expected.distance, 1e-6) << "point " << p.transpose();
        // The reported closest point is on the reported triangle, at the reported distance.
        const Eigen::Vector3i& f = mesh.triangles[c.triangle];
        const ClosestPointResult r = ClosestPointOnTriangle(p, pos[f[0]], pos[f[1]], pos[f[2]]);
        EXPECT_EQ(r.distance, c.distance);
        EXPECT_EQ((r.point - c.point).norm(), 0.0);
      } else if (expected.distance > radius + 1e-6) {
        EXPECT_FALSE(hit) << "point " << p.transpose();
      }
    }
  }
  EXPECT_GT(found, compared / 4);  // the points do probe the query, not only its cut-off
}

// The query's cheap rejections do run: in the enamel shell, where the tracer queries, most
// triangles that Embree's traversal hands to the callback are rejected by the 32-byte distance
// bound before any vertex is read, and only a few form a closest point. (Both rejections only
// save time — results are the same without them, which the test above cannot see; the ball of
// bench/cycles_scenes measured 74 callbacks per query, 64 % rejected by the bound.)
TEST(DentinClosestPointTest, MostTrianglesAreRejectedByTheDistanceBound) {
  Scene scene;
  scene.teeth.push_back(MakeSphereTooth(4, 2, MakeMedium(Rgb::Ones(), Rgb::Ones()),
                                        MakeMedium(Rgb::Ones(), Rgb::Ones()), 4));
  EmbreeScene embree(scene);
  std::mt19937_64 rng(23);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(2.2, 3.8);  // radii in the enamel shell
  DentinQueryCounts counts;
  int found = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d p = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized() * u(rng);
    DentinClosestPoint c;
    found += embree.ClosestDentinPoint(0, p, 2.0, &c, &counts);
  }
  EXPECT_EQ(found, 2000);
  EXPECT_EQ(counts.queries, 2000u);
  const double per_query = double(counts.callbacks) / counts.queries;
  const double by_bound = double(counts.rejected_by_bound) / counts.callbacks;
  const double by_squared = double(counts.rejected_by_squared_distance) / counts.callbacks;
  const double formed = 1 - by_bound - by_squared;
  RecordProperty("callbacks_per_query", std::to_string(per_query));
  std::printf(
      "callbacks per query %.1f; rejected by the bound %.3f, by the squared distance "
      "%.3f; closest points formed %.3f\n",
      per_query, by_bound, by_squared, formed);
  EXPECT_GT(per_query, 10);  // the traversal does hand over many triangles per query
  EXPECT_GT(by_bound, 0.5);
  EXPECT_LT(formed, 0.15);
}

// The candidate grid (EmbreeScene::EnableDentinCandidateGrids, the tracer's default) must give
// the brute-force nearest distance exactly — its lists hold every triangle that can be nearest in
// the cell, and the minimum over them is the same minimum — at the rest shape and after the
// dentin moves (the grid is rebuilt empty), for points in, near and beyond the radius, and
// whichever query fills a cell first. (A list gathered to d(c) + h instead of d(c) + 2h misses
// the nearest triangle for points near the cells' corners: 18–195 of these points per cell size.
// So do a half-space bound of the wrong sign, d + u·n, and a stop along the list that takes the
// directions' cone as cos φ cos θ, without the sin φ sin θ term.)
TEST(DentinClosestPointTest, CandidateGridMatchesBruteForceExactly) {
  Scene scene;
  scene.teeth.push_back(MakeSphereTooth(4, 2, MakeMedium(Rgb::Ones(), Rgb::Ones()),
                                        MakeMedium(Rgb::Ones(), Rgb::Ones()), 4));
  scene.teeth[0].dentin_modes = StretchModes(scene.teeth[0].dentin_mesh, 0.3);
  const double radius = 2.0;
  for (const double cell : {0.05, 0.4, 1.0}) {
    EmbreeScene embree(scene);
    embree.EnableDentinCandidateGrids(radius, cell);
    const TriangleMesh& mesh = scene.teeth[0].dentin_mesh;
    const DentinBlendShape& shape = embree.blend_shape(0);
    std::mt19937_64 rng(29);
    std::uniform_real_distribution<double> u(-4.5, 4.5);
    int found = 0, mismatched = 0;
    DentinQueryCounts counts;
    for (const Eigen::Vector3d& weights :
         {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.8, -0.5, 0.3), Eigen::Vector3d(-1, 1, 1)}) {
      embree.SetDentinWeights(0, weights);
      std::vector<Eigen::Vector3d> pos = mesh.positions;
      shape.Deform(weights, &pos);
      // Many points per cell: clustered around a few centres, so that most queries land in a
      // cell another query filled.
      std::normal_distribution<double> jitter(0.0, 0.15);
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();
      for (int i = 0; i < 3000; ++i) {
        if (i % 60 == 0) centre = Eigen::Vector3d(u(rng), u(rng), u(rng));
        const Eigen::Vector3d p = centre + Eigen::Vector3d(jitter(rng), jitter(rng), jitter(rng));
        const BruteForce expected = NearestTriangle(mesh, pos, p);
        DentinClosestPoint c;
        const bool hit = embree.ClosestDentinPoint(0, p, radius, &c, &counts);
        if (expected.distance < radius) {
          ++found;
          if (!hit || c.distance != expected.distance) {
            ++mismatched;
            continue;
          }
          const Eigen::Vector3i& f = mesh.triangles[c.triangle];
          const ClosestPointResult r = ClosestPointOnTriangle(p, pos[f[0]], pos[f[1]], pos[f[2]]);
          EXPECT_EQ(r.distance, c.distance);
          EXPECT_EQ((r.point - c.point).norm(), 0.0);
        } else {
          mismatched += hit;
        }
      }
    }
    EXPECT_EQ(mismatched, 0) << "cell " << cell;
    EXPECT_GT(found, 3000);  // of 9,000: the points do probe the query, not only its cut-off
    // Points beyond the grid's box (the dentin's grown by the radius) traverse.
    EXPECT_GT(counts.grid_queries, counts.queries / 2);
    if (cell >= 0.4) {
      EXPECT_LT(counts.grid_fills, counts.queries / 4);  // most reuse a cell
    }
    // The half-space bound does the work (without it, every listed triangle before the stop
    // would go to the callback's bounds): the exactness above is tested with it.
    EXPECT_GT(counts.rejected_by_half_space, counts.callbacks) << "cell " << cell;
  }
}

// Filled from two threads, in opposite orders, the grid answers every query as one thread alone
// does, triangle and barycentrics included (the lists depend on the cell alone). (It tests about
// as many triangles per query as the traversal hands its callback — the lists must hold every
// triangle within d(c) + 2h — and saves the traversal itself: bench/README.md.)
TEST(DentinClosestPointTest, CandidateGridIsDeterministicWhateverFillsFirst) {
  Scene scene;
  scene.teeth.push_back(MakeSphereTooth(4, 2, MakeMedium(Rgb::Ones(), Rgb::Ones()),
                                        MakeMedium(Rgb::Ones(), Rgb::Ones()), 4));
  std::mt19937_64 rng(31);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(2.2, 3.8);  // the enamel shell
  std::vector<Eigen::Vector3d> points(20000);
  for (Eigen::Vector3d& p : points) {
    p = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized() * u(rng);
  }
  EmbreeScene serial(scene), parallel(scene), traversal(scene);
  serial.EnableDentinCandidateGrids(2.0);
  parallel.EnableDentinCandidateGrids(2.0);
  std::vector<DentinClosestPoint> a(points.size()), b(points.size());
  DentinQueryCounts grid_counts, traversal_counts;
  for (size_t i = 0; i < points.size(); ++i) {
    serial.ClosestDentinPoint(0, points[i], 2.0, &a[i], &grid_counts);
    DentinClosestPoint c;
    traversal.ClosestDentinPoint(0, points[i], 2.0, &c, &traversal_counts);
  }
  std::thread forward([&] {
    for (size_t i = 0; i < points.size(); ++i)
      parallel.ClosestDentinPoint(0, points[i], 2.0, &b[i]);
  });
  std::vector<DentinClosestPoint> b2(points.size());
  for (size_t i = points.size(); i-- > 0;) parallel.ClosestDentinPoint(0, points[i], 2.0, &b2[i]);
  forward.join();
  for (size_t i = 0; i < points.size(); ++i) {
    ASSERT_EQ(a[i].triangle, b[i].triangle) << i;
    ASSERT_EQ(a[i].triangle, b2[i].triangle) << i;
    ASSERT_EQ(a[i].distance, b[i].distance) << i;
    ASSERT_EQ(a[i].b[0], b2[i].b[0]) << i;
  }
  const double grid_tests = double(grid_counts.callbacks) / grid_counts.queries;
  const double traversal_tests = double(traversal_counts.callbacks) / traversal_counts.queries;
  std::printf(
      "triangles tested per query: grid %.1f (%.0f%% of queries filled a cell), "
      "traversal %.1f\n",
      grid_tests, 100.0 * grid_counts.grid_fills / grid_counts.queries, traversal_tests);
}

}  // namespace
}  // namespace ivory
