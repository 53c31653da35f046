// EmbreeScene::IntersectAll, the shadow rays' single traversal that gathers every crossing:
// sorted, its hits must be the chain of nearest hits that one Intersect per crossing finds
// (restarting just past each crossing), on nested and side-by-side closed meshes, after the
// dentin moves (refit), and it must say when its buffer overflowed rather than drop crossings.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <tuple>
#include <vector>

#include "render/embree_scene.h"
#include "tests/test_scenes.h"

namespace ivory {
namespace {

using testing::MakeMedium;
using testing::MakeSphereTooth;
using testing::StretchModes;

constexpr double kRestart = 1e-4;  // the tracer's kRayEpsilon

// Two sphere teeth side by side (enamel r 4, dentin r 2): a ray crosses up to eight surfaces.
Scene TwoTeeth() {
  Scene scene;
  for (double x : {-4.5, 4.5}) {
    Tooth t = MakeSphereTooth(4, 2, MakeMedium(Rgb::Ones(), Rgb::Ones()),
                              MakeMedium(Rgb::Ones(), Rgb::Ones()), 3);
    for (auto* mesh : {&t.enamel_mesh, &t.dentin_mesh}) {
      for (Eigen::Vector3d& p : mesh->positions) p.x() += x;
    }
    t.dentin_modes = StretchModes(t.dentin_mesh, 0.3);
    scene.teeth.push_back(t);
  }
  return scene;
}

struct Crossing {
  int geometry, triangle;
  double t;  // from the ray's origin
};

// One Intersect per crossing, restarting kRestart past it, as the tracer's NextHit does.
std::vector<Crossing> Chain(const EmbreeScene& embree, const Eigen::Vector3d& o,
                            const Eigen::Vector3d& d, double t_max) {
  std::vector<Crossing> out;
  double t0 = 0;
  SurfaceHit hit;
  while (embree.Intersect(o + t0 * d, d, t0 > 0 ? kRestart : 0.0, t_max - t0, &hit)) {
    t0 += hit.t;
    out.push_back({hit.geometry, hit.triangle, t0});
  }
  return out;
}

std::vector<Crossing> Gathered(const EmbreeScene& embree, const Eigen::Vector3d& o,
                               const Eigen::Vector3d& d, double t_max, int* count) {
  std::vector<EmbreeScene::RawHit> raw(64);
  *count = embree.IntersectAll(o, d, 0.0, t_max, raw.data(), static_cast<int>(raw.size()));
  std::vector<Crossing> out;
  if (*count < 0) return out;
  raw.resize(*count);
  std::sort(raw.begin(), raw.end(), [](const auto& a, const auto& b) {
    return std::tie(a.t, a.geometry, a.triangle) < std::tie(b.t, b.geometry, b.triangle);
  });
  double last = -1;
  for (const EmbreeScene::RawHit& h : raw) {
    SurfaceHit hit;
    embree.RefineHit(o, d, h, &hit);
    if (last >= 0 && hit.t - last <= kRestart) continue;  // an edge's second triangle
    out.push_back({hit.geometry, hit.triangle, hit.t});
    last = hit.t;
  }
  return out;
}

TEST(IntersectAllTest, SortedHitsAreTheChainOfNearestHits) {
  Scene scene = TwoTeeth();
  EmbreeScene embree(scene);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int rays = 0, crossings = 0, max_crossings = 0;
  for (const Eigen::Vector3d& weights :
       {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.8, -0.5, 0.3)}) {
    embree.SetDentinWeights(0, weights);
    embree.SetDentinWeights(1, -weights);
    for (int i = 0; i < 2000; ++i) {
      // Origins inside the teeth (as a shadow ray's) and outside them.
      const Eigen::Vector3d o(8 * u(rng), 4 * u(rng), 4 * u(rng));
      // Every other ray runs along the row of teeth, through both.
      Eigen::Vector3d d(u(rng), u(rng), u(rng));
      if (i % 2) d = Eigen::Vector3d(o.x() < 0 ? 1 : -1, 0.2 * u(rng), 0.2 * u(rng));
      if (d.norm() < 1e-3) continue;
      d.normalize();
      const double t_max = i % 2 ? 1e3 : 6.0;  // to a far light, and stopping inside a tooth
      const std::vector<Crossing> chain = Chain(embree, o, d, t_max);
      int count = 0;
      const std::vector<Crossing> gathered = Gathered(embree, o, d, t_max, &count);
      ASSERT_GE(count, 0);
      ASSERT_EQ(gathered.size(), chain.size()) << "ray " << i;
      for (size_t k = 0; k < chain.size(); ++k) {
        EXPECT_EQ(gathered[k].geometry, chain[k].geometry) << "ray " << i << " crossing " << k;
        EXPECT_NEAR(gathered[k].t, chain[k].t, 1e-6) << "ray " << i << " crossing " << k;
      }
      ++rays;
      crossings += static_cast<int>(chain.size());
      max_crossings = std::max(max_crossings, static_cast<int>(chain.size()));
    }
  }
  // The rays must have exercised many crossings per ray, not just empty space.
  EXPECT_GT(double(crossings) / rays, 1.5);
  EXPECT_GE(max_crossings, 6);  // through both teeth
}

TEST(IntersectAllTest, ReportsAnOverflowInsteadOfDroppingCrossings) {
  Scene scene = TwoTeeth();
  EmbreeScene embree(scene);
  // Along the x axis through both teeth: eight crossings.
  const Eigen::Vector3d o(-20, 0.01, 0.02), d(1, 0, 0);
  std::vector<EmbreeScene::RawHit> raw(8);
  EXPECT_EQ(embree.IntersectAll(o, d, 0.0, 100.0, raw.data(), 8), 8);
  EXPECT_EQ(embree.IntersectAll(o, d, 0.0, 100.0, raw.data(), 7), -1);
  EXPECT_EQ(embree.IntersectAll(o, d, 0.0, 18.0, raw.data(), 7), 3);    // t_max ends the ray
  EXPECT_EQ(embree.IntersectAll(o, d, 20.0, 100.0, raw.data(), 7), 4);  // t_min starts it
}

// Several dentins moved with one commit of the scene (EmbreeScene::SetDentinWeights of a list,
// what a fit's evaluation point does) are where moving them one by one puts them: the same chain
// of crossings for every ray, and one that differs from the unmoved scene's (the move took
// effect; a batch that forgot its commit would trace the old BVH).
TEST(IntersectAllTest, MovingSeveralDentinsAtOnceIsMovingThemOneByOne) {
  Scene scene = TwoTeeth();
  EmbreeScene one_by_one(scene), at_once(scene), unmoved(scene);
  const Eigen::Vector3d w0(0.8, -0.5, 0.3), w1(-0.6, 0.9, 0.2);
  one_by_one.SetDentinWeights(0, w0);
  one_by_one.SetDentinWeights(1, w1);
  at_once.SetDentinWeights({{0, w0}, {1, w1}});
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int differs_from_unmoved = 0, crossings = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d o(8 * u(rng), 4 * u(rng), 4 * u(rng));
    Eigen::Vector3d d(u(rng), u(rng), u(rng));
    if (d.norm() < 1e-3) continue;
    d.normalize();
    const std::vector<Crossing> a = Chain(one_by_one, o, d, 1e3);
    const std::vector<Crossing> b = Chain(at_once, o, d, 1e3);
    const std::vector<Crossing> c = Chain(unmoved, o, d, 1e3);
    ASSERT_EQ(a.size(), b.size()) << "ray " << i;
    for (size_t k = 0; k < a.size(); ++k) {
      EXPECT_EQ(std::tie(a[k].geometry, a[k].triangle, a[k].t),
                std::tie(b[k].geometry, b[k].triangle, b[k].t))
          << "ray " << i << ", crossing " << k;
    }
    crossings += static_cast<int>(a.size());
    bool same = a.size() == c.size();
    for (size_t k = 0; same && k < a.size(); ++k) same = a[k].t == c[k].t;
    differs_from_unmoved += !same;
  }
  EXPECT_GT(crossings, 2000);
  EXPECT_GT(differs_from_unmoved, 300);  // 438 of 2,000
}

}  // namespace
}  // namespace ivory
