// Small analytic scenes for renderer and gradient tests: spheres and boxes as closed meshes,
// a camera looking at the origin, and scenes assembled in memory (no files).
#ifndef IVORY_TESTS_TEST_SCENES_H_
#define IVORY_TESTS_TEST_SCENES_H_

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "data/image.h"
#include "data/scene.h"

namespace ivory {
namespace testing {

// Icosphere of radius r around c, `subdivisions` loop subdivisions, outward orientation.
inline TriangleMesh MakeSphere(const Eigen::Vector3d& c, double r, int subdivisions = 3) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      mid[key] = static_cast<int>(v.size()) - 1;
      return static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> g;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]),
                d = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], a, d});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], d, b});
      g.push_back({a, b, d});
    }
    f.swap(g);
  }
  TriangleMesh mesh;
  for (const auto& p : v) mesh.positions.push_back(c + r * p);
  mesh.triangles = f;
  return mesh;
}

// Axis-aligned box [lo, hi], outward orientation.
inline TriangleMesh MakeBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) {
    m.positions.push_back(
        {(i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z()});
  }
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

// Point lights "L0", "L1", ... at `positions`, each of radiant intensity `intensity`.
inline void AddPointLights(const std::vector<Eigen::Vector3d>& positions, double intensity,
                           Scene* scene) {
  for (size_t i = 0; i < positions.size(); ++i) {
    PointLight light;
    light.name = "L" + std::to_string(i);
    light.position = positions[i];
    light.intensity = Rgb::Constant(intensity);
    scene->lights.push_back(light);
  }
}

// A camera at `eye` looking at the origin, OpenCV frame (y down roughly = -world y).
inline Camera LookAtCamera(const std::string& name, const Eigen::Vector3d& eye, int width,
                           int height, double focal) {
  const Eigen::Vector3d z = (-eye).normalized();
  Eigen::Vector3d x = Eigen::Vector3d(0, -1, 0).cross(z);
  if (x.norm() < 1e-9) x = Eigen::Vector3d(1, 0, 0);
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.row(0) = x.transpose();
  r.row(1) = y.transpose();
  r.row(2) = z.transpose();
  Camera c;
  c.name = name;
  c.width = width;
  c.height = height;
  c.fx = c.fy = focal;
  c.cx = width / 2.0;
  c.cy = height / 2.0;
  c.world_to_camera.leftCols<3>() = r;
  c.world_to_camera.col(3) = -r * eye;
  return c;
}

inline Medium MakeMedium(const Rgb& sigma_t, const Rgb& albedo, double g1 = 0.6, double g2 = -0.3,
                         double beta = 0.8) {
  Medium m;
  m.sigma_t = sigma_t;
  m.albedo = albedo;
  m.phase.beta = Rgb::Constant(beta);
  m.phase.g1 = Rgb::Constant(g1);
  m.phase.g2 = Rgb::Constant(g2);
  return m;
}

// A tooth made of two concentric spheres (enamel radius re, dentin radius rd) at the origin.
inline Tooth MakeSphereTooth(double re, double rd, const Medium& enamel, const Medium& dentin,
                             int subdivisions = 3) {
  Tooth t;
  t.name = "sphere";
  t.enamel_mesh = MakeSphere(Eigen::Vector3d::Zero(), re, subdivisions);
  t.dentin_mesh = MakeSphere(Eigen::Vector3d::Zero(), rd, subdivisions);
  t.enamel = enamel;
  t.dentin = dentin;
  return t;
}

// The smoke scene: a two-region sphere tooth (enamel r 4, dentin r 2) seen from 60 mm by a 24x16
// camera, one point light above and to the side, 4 spp.
inline Scene LitSphereToothScene(int subdivisions = 3) {
  Scene scene;
  scene.render.spp = 4;
  scene.cameras.push_back(LookAtCamera("c", {0, 0, 60}, 24, 16, 120));
  PointLight light;
  light.name = "L";
  light.position = {20, -30, 80};
  light.intensity = Rgb::Constant(1e4);
  scene.lights.push_back(light);
  scene.teeth.push_back(MakeSphereTooth(4, 2, MakeMedium(Rgb(1.0, 1.2, 1.5), Rgb(0.99, 0.98, 0.97)),
                                        MakeMedium(Rgb(3, 3.5, 4), Rgb(0.95, 0.9, 0.8)),
                                        subdivisions));
  return scene;
}

// Three dentin modes: `dentin` stretched by a factor 1 + amount about `centre` along z (buccal),
// x and y.
inline std::vector<TriangleMesh> StretchModes(
    const TriangleMesh& dentin, double amount,
    const Eigen::Vector3d& centre = Eigen::Vector3d::Zero()) {
  std::vector<TriangleMesh> modes;
  for (int axis : {2, 0, 1}) {
    TriangleMesh m = dentin;
    for (auto& p : m.positions) p[axis] = centre[axis] + (p[axis] - centre[axis]) * (1 + amount);
    modes.push_back(m);
  }
  return modes;
}

// ---- An independent reference for the renderer's expected values (no Embree): ray casting in
// double precision against the same meshes, and the boundary and priority rules of
// ARCHITECTURE.md §3 written out again, so that analytic tests compare two implementations.

// Median-split BVH over a triangle mesh; nearest two-sided hit in double precision.
class ReferenceMesh {
 public:
  explicit ReferenceMesh(const TriangleMesh& mesh) : v_(mesh.positions), f_(mesh.triangles) {
    order_.resize(f_.size());
    for (size_t i = 0; i < f_.size(); ++i) order_[i] = static_cast<int>(i);
    if (!f_.empty()) Build(0, static_cast<int>(f_.size()));
  }

  // Nearest hit with t in (t_min, t_max) along o + t d, triangle `skip` excluded.
  bool Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max,
                 int skip, double* t, int* triangle) const {
    if (nodes_.empty()) return false;
    bool found = false;
    int stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes_[stack[--top]];
      if (!HitsBox(n, o, d, t_min, t_max)) continue;
      if (n.left < 0) {
        for (int i = n.begin; i < n.end; ++i) {
          const int tri = order_[i];
          if (tri == skip) continue;
          double th;
          if (HitsTriangle(tri, o, d, t_min, t_max, &th)) {
            t_max = th;
            *t = th;
            *triangle = tri;
            found = true;
          }
        }
      } else {
        stack[top++] = n.left;
        stack[top++] = n.right;
      }
    }
    return found;
  }

  // Unit geometric normal (v1 - v0) x (v2 - v0), outward for an outward-oriented mesh.
  Eigen::Vector3d Normal(int tri) const {
    const Eigen::Vector3i& f = f_[tri];
    return (v_[f[1]] - v_[f[0]]).cross(v_[f[2]] - v_[f[0]]).normalized();
  }

  // Lower and upper corners of the mesh's bounding box.
  const Eigen::Vector3d& lo() const { return nodes_[0].lo; }
  const Eigen::Vector3d& hi() const { return nodes_[0].hi; }

 private:
  struct Node {
    Eigen::Vector3d lo, hi;
    int begin = 0, end = 0, left = -1, right = -1;
  };

  Eigen::Vector3d Centroid(int tri) const {
    const Eigen::Vector3i& f = f_[tri];
    return (v_[f[0]] + v_[f[1]] + v_[f[2]]) / 3.0;
  }

  int Build(int begin, int end) {
    Node node;
    node.begin = begin;
    node.end = end;
    const double inf = std::numeric_limits<double>::infinity();
    node.lo.setConstant(inf);
    node.hi.setConstant(-inf);
    Eigen::Vector3d clo = node.lo, chi = node.hi;
    for (int i = begin; i < end; ++i) {
      for (int k = 0; k < 3; ++k) {
        node.lo = node.lo.cwiseMin(v_[f_[order_[i]][k]]);
        node.hi = node.hi.cwiseMax(v_[f_[order_[i]][k]]);
      }
      clo = clo.cwiseMin(Centroid(order_[i]));
      chi = chi.cwiseMax(Centroid(order_[i]));
    }
    // Padding keeps hits on a box face that is flat in one axis (rounding of the slab test).
    const Eigen::Vector3d pad =
        Eigen::Vector3d::Constant(1e-9) + 1e-9 * node.lo.cwiseAbs().cwiseMax(node.hi.cwiseAbs());
    node.lo -= pad;
    node.hi += pad;
    const int index = static_cast<int>(nodes_.size());
    nodes_.push_back(node);
    if (end - begin <= 4) return index;
    int axis;
    (chi - clo).maxCoeff(&axis);
    const int mid = (begin + end) / 2;
    std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                     [&](int a, int b) { return Centroid(a)[axis] < Centroid(b)[axis]; });
    const int left = Build(begin, mid);
    const int right = Build(mid, end);
    nodes_[index].left = left;
    nodes_[index].right = right;
    return index;
  }

  static bool HitsBox(const Node& n, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t0,
                      double t1) {
    for (int k = 0; k < 3; ++k) {
      if (d[k] == 0) {
        if (o[k] < n.lo[k] || o[k] > n.hi[k]) return false;
        continue;
      }
      double a = (n.lo[k] - o[k]) / d[k], b = (n.hi[k] - o[k]) / d[k];
      if (a > b) std::swap(a, b);
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
      if (t0 > t1) return false;
    }
    return true;
  }

  // Möller–Trumbore, two-sided, edges included.
  bool HitsTriangle(int tri, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                    double t_max, double* t) const {
    const Eigen::Vector3i& f = f_[tri];
    const Eigen::Vector3d e1 = v_[f[1]] - v_[f[0]], e2 = v_[f[2]] - v_[f[0]];
    const Eigen::Vector3d p = d.cross(e2);
    const double det = e1.dot(p);
    if (det == 0) return false;
    const Eigen::Vector3d s = o - v_[f[0]];
    const double u = s.dot(p) / det;
    if (u < 0 || u > 1) return false;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) / det;
    if (v < 0 || u + v > 1) return false;
    *t = e2.dot(q) / det;
    return *t > t_min && *t < t_max;
  }

  std::vector<Eigen::Vector3d> v_;
  std::vector<Eigen::Vector3i> f_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
};

// Unpolarised dielectric Fresnel reflectance entering index eta from 1 (the thin layer: the same
// from either side), written independently of model/fresnel.
inline double ReferenceFresnel(double cos_i, double eta) {
  if (eta == 1.0) return 0.0;
  cos_i = std::min(1.0, std::abs(cos_i));
  const double cos_t = std::sqrt(std::max(0.0, 1.0 - (1.0 - cos_i * cos_i) / (eta * eta)));
  const double rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
  const double rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
  return 0.5 * (rs * rs + rp * rp);
}

enum class ReferenceKind { kEnamel, kDentin, kGums, kDiffuse };

// The surfaces of a Scene in the renderer's geometry order (per tooth enamel then dentin; gums;
// diffuse), with which-surfaces-am-I-inside flags resolved by dentin > enamel > gums > air.
// Only constant surface absorption (no textures).
class ReferenceScene {
 public:
  struct Hit {
    double t = 0;
    int geometry = -1;
    int triangle = -1;
    Eigen::Vector3d normal;
  };
  using State = std::vector<char>;  // inside flag per geometry

  explicit ReferenceScene(const Scene& scene) : scene_(scene) {
    for (int i = 0; i < static_cast<int>(scene.teeth.size()); ++i) {
      Add(ReferenceKind::kEnamel, i, scene.teeth[i].enamel_mesh);
      Add(ReferenceKind::kDentin, i, scene.teeth[i].dentin_mesh);
    }
    for (int i = 0; i < static_cast<int>(scene.gums.size()); ++i) {
      Add(ReferenceKind::kGums, i, scene.gums[i].mesh);
    }
    for (int i = 0; i < static_cast<int>(scene.diffuse.size()); ++i) {
      Add(ReferenceKind::kDiffuse, i, scene.diffuse[i].mesh);
    }
  }

  int num_geometries() const { return static_cast<int>(kind_.size()); }
  ReferenceKind kind(int g) const { return kind_[g]; }
  State EmptyState() const { return State(kind_.size(), 0); }

  // Nearest surface in (1e-7, t_max); `skip_*` names the triangle the ray starts on.
  bool Nearest(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_max, int skip_geometry,
               int skip_triangle, Hit* hit) const {
    bool found = false;
    for (int g = 0; g < num_geometries(); ++g) {
      double t;
      int tri;
      if (meshes_[g].Intersect(o, d, 1e-7, t_max, g == skip_geometry ? skip_triangle : -1, &t,
                               &tri)) {
        t_max = t;
        hit->t = t;
        hit->geometry = g;
        hit->triangle = tri;
        found = true;
      }
    }
    if (found) hit->normal = meshes_[hit->geometry].Normal(hit->triangle);
    return found;
  }

  // The geometry whose region applies (-1: air): dentin > enamel > gums, lowest index first.
  int Resolve(const State& state) const {
    for (ReferenceKind k : {ReferenceKind::kDentin, ReferenceKind::kEnamel, ReferenceKind::kGums}) {
      for (int g = 0; g < num_geometries(); ++g) {
        if (state[g] && kind_[g] == k) return g;
      }
    }
    return -1;
  }

  // The medium of a region (Resolve's result, not air).
  const Medium& MediumOf(int region) const {
    const int o = object_[region];
    switch (kind_[region]) {
      case ReferenceKind::kEnamel:
        return scene_.teeth[o].enamel;
      case ReferenceKind::kDentin:
        return scene_.teeth[o].dentin;
      default:
        return scene_.gums[o].medium;
    }
  }
  Rgb SigmaT(int region) const { return region < 0 ? Rgb::Zero() : MediumOf(region).sigma_t; }

  // The thin layer of an enamel or gums boundary.
  const Surface& SurfaceOf(int g) const {
    return kind_[g] == ReferenceKind::kGums ? scene_.gums[object_[g]].surface
                                            : scene_.teeth[object_[g]].surface;
  }
  const Rgb& DiffuseAlbedo(int g) const { return scene_.diffuse[object_[g]].albedo; }

  // Transmittance of the straight segment p + t d, t in (0, distance), boundary factors
  // (1 - F) a included; zero when a diffuse surface blocks it.
  Rgb Transmittance(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double distance,
                    State state, int skip_geometry = -1, int skip_triangle = -1) const {
    Rgb tr = Rgb::Ones();
    Eigen::Vector3d o = p;
    for (int event = 0; event < 100000; ++event) {
      Hit h;
      const bool found = Nearest(o, d, distance, skip_geometry, skip_triangle, &h);
      const int region = Resolve(state);
      tr *= (-SigmaT(region) * (found ? h.t : distance)).exp();
      if (!found) return tr;
      if (kind_[h.geometry] == ReferenceKind::kDiffuse) return Rgb::Zero();
      const double cos_dn = d.dot(h.normal);
      state[h.geometry] = cos_dn < 0;
      if (Resolve(state) != region && kind_[h.geometry] != ReferenceKind::kDentin) {
        const Surface& s = SurfaceOf(h.geometry);
        tr *= (1 - ReferenceFresnel(cos_dn, s.eta)) * s.absorption;
      }
      o += h.t * d;
      distance -= h.t;
      skip_geometry = h.geometry;
      skip_triangle = h.triangle;
    }
    return Rgb::Zero();
  }

  // Expected radiance of a camera path o + t d with max_depth = 1 in a scene whose media all
  // have albedo 0: the light connection at the first diffuse hit, summed exactly over the tree
  // of Fresnel branches (reflect with weight F, transmit with (1 - F) a) with the expected
  // transmittance along each segment. Branches whose largest weight is below `cutoff` are
  // dropped; a bound on what they could have contributed is added to *neglected (per channel).
  Rgb ExpectedFirstDiffuseRadiance(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                   const PointLight& light, Rgb* neglected,
                                   double cutoff = 1e-6) const {
    // Largest light connection a diffuse surface can make, per channel: A/π I / r², r at least
    // the distance from the light to the diffuse meshes' bounding boxes.
    Rgb lmax = Rgb::Zero();
    for (int g = 0; g < num_geometries(); ++g) {
      if (kind_[g] != ReferenceKind::kDiffuse) continue;
      const Eigen::Vector3d gap = (meshes_[g].lo() - light.position)
                                      .cwiseMax(light.position - meshes_[g].hi())
                                      .cwiseMax(Eigen::Vector3d::Zero());
      lmax = lmax.max(DiffuseAlbedo(g) / kRefPi * light.intensity / gap.squaredNorm());
    }
    return Branch(o, d, EmptyState(), Rgb::Ones(), -1, -1, 0, light, lmax, cutoff, neglected);
  }

 private:
  static constexpr double kRefPi = 3.14159265358979323846;

  void Add(ReferenceKind kind, int object, const TriangleMesh& mesh) {
    kind_.push_back(kind);
    object_.push_back(object);
    meshes_.emplace_back(mesh);
  }

  Rgb Branch(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const State& state, Rgb w,
             int skip_geometry, int skip_triangle, int events, const PointLight& light,
             const Rgb& lmax, double cutoff, Rgb* neglected) const {
    if (w.maxCoeff() < cutoff || events > 400) {
      *neglected += w * lmax;
      return Rgb::Zero();
    }
    Hit h;
    if (!Nearest(o, d, std::numeric_limits<double>::infinity(), skip_geometry, skip_triangle, &h)) {
      return Rgb::Zero();  // escaped: black background
    }
    const int region = Resolve(state);
    w *= (-SigmaT(region) * h.t).exp();
    const Eigen::Vector3d x = o + h.t * d;
    const double cos_dn = d.dot(h.normal);
    if (kind_[h.geometry] == ReferenceKind::kDiffuse) {
      const Eigen::Vector3d n = cos_dn < 0 ? h.normal : Eigen::Vector3d(-h.normal);
      Eigen::Vector3d wl = light.position - x;
      const double r = wl.norm();
      wl /= r;
      const double cos_l = n.dot(wl);
      if (cos_l <= 0) return Rgb::Zero();
      const Rgb tl = Transmittance(x, wl, r, state, h.geometry, h.triangle);
      return w * DiffuseAlbedo(h.geometry) / kRefPi * cos_l * tl * light.intensity / (r * r);
    }
    State next = state;
    next[h.geometry] = cos_dn < 0;
    if (Resolve(next) == region || kind_[h.geometry] == ReferenceKind::kDentin) {
      return Branch(x, d, next, w, h.geometry, h.triangle, events + 1, light, lmax, cutoff,
                    neglected);
    }
    const Surface& s = SurfaceOf(h.geometry);
    const double f = ReferenceFresnel(cos_dn, s.eta);
    Rgb out = Branch(x, d, next, w * (1 - f) * s.absorption, h.geometry, h.triangle, events + 1,
                     light, lmax, cutoff, neglected);
    if (f > 0) {
      out += Branch(x, d - 2 * cos_dn * h.normal, state, w * f, h.geometry, h.triangle, events + 1,
                    light, lmax, cutoff, neglected);
    }
    return out;
  }

  const Scene& scene_;
  std::vector<ReferenceKind> kind_;
  std::vector<int> object_;
  std::vector<ReferenceMesh> meshes_;
};

// Unit world direction of the camera ray through image point (px, py) (OpenCV pinhole,
// ARCHITECTURE.md §2), and the camera centre; written independently of render/pinhole_camera.
inline Eigen::Vector3d ReferenceCameraCenter(const Camera& c) {
  return -c.world_to_camera.leftCols<3>().transpose() * c.world_to_camera.col(3);
}
inline Eigen::Vector3d ReferenceCameraRay(const Camera& c, double px, double py) {
  const Eigen::Vector3d d((px - c.cx) / c.fx, (py - c.cy) / c.fy, 1.0);
  return (c.world_to_camera.leftCols<3>().transpose() * d).normalized();
}

// ---- Statistics of renders against a reference, for tests with computed tolerances.

// Per pixel and channel (index (y * width + x) * 3 + c): the mean over `renders` independent
// renders (seeds first_seed, first_seed + 1, ...) and the standard error of that mean, from the
// sample variance across the renders.
struct RenderStatistics {
  int width = 0, height = 0, renders = 0;
  std::vector<double> mean, standard_error;
};

// The estimator tests that take their standard errors from the spread of a few dozen renders
// render with independent numbers (RenderOptions::stratified = false). Such an SE is valid for
// any unbiased estimator but guards a cell only when its renders' spread covers what they may
// all have missed: a rare large contribution (a sliver of the pixel beside a silhouette, a rare
// branch). Stratified pixel samples shrink the smooth part of the spread by orders of magnitude
// (a 32-point scrambled net) and leave such a miss unguarded. The stratified sampler is tested
// on its own (render/path_sampler_test.cc) and against these independent renders
// (tests/stratified_sampling_test.cc).
inline RenderStatistics MeasureRenders(const std::function<Image(uint64_t seed)>& render,
                                       int renders, uint64_t first_seed) {
  RenderStatistics s;
  s.renders = renders;
  std::vector<Image> images;
  for (int k = 0; k < renders; ++k) images.push_back(render(first_seed + k));
  s.width = images[0].width;
  s.height = images[0].height;
  const size_t n = images[0].pixels.size();
  s.mean.assign(n, 0.0);
  s.standard_error.assign(n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    double sum = 0;
    for (const Image& image : images) sum += image.pixels[i];
    s.mean[i] = sum / renders;
    double ss = 0;  // two passes: no cancellation for small variances
    for (const Image& image : images) {
      const double d = image.pixels[i] - s.mean[i];
      ss += d * d;
    }
    s.standard_error[i] = std::sqrt(ss / (renders - 1) / renders);
  }
  return s;
}

// Box-filtered reference pixel values (same indexing as RenderStatistics): the midpoint rule on
// n x n sub-pixel camera rays. `radiance(origin, direction, fine, &neglected)` is the expected
// radiance of one camera ray (`fine` asks for its most accurate quadrature; `neglected` gets a
// bound on anything it dropped). The error bound per pixel is |Q_fine - Q_coarse| with Q_coarse
// on (n/2) x (n/2) rays and fine = false — conservative when the error falls at least like 1/n
// (discontinuous integrands), far more so for smooth ones — plus the neglected bound, plus 1e-6
// relative for the renders' float pixels.
struct PixelReference {
  std::vector<double> value, bound;
};

using RayRadiance = std::function<Rgb(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                      bool fine, Rgb* neglected)>;

inline PixelReference ComputePixelReference(const Camera& camera, int n,
                                            const RayRadiance& radiance) {
  PixelReference ref;
  ref.value.assign(size_t(camera.width) * camera.height * 3, 0.0);
  ref.bound.assign(ref.value.size(), 0.0);
  const Eigen::Vector3d o = ReferenceCameraCenter(camera);
  auto integrate = [&](int x, int y, int m, bool fine, Rgb* neglected) {
    Rgb sum = Rgb::Zero();
    Rgb dropped = Rgb::Zero();
    for (int j = 0; j < m; ++j) {
      for (int i = 0; i < m; ++i) {
        const Eigen::Vector3d d = ReferenceCameraRay(camera, x + (i + 0.5) / m, y + (j + 0.5) / m);
        sum += radiance(o, d, fine, &dropped);
      }
    }
    *neglected = dropped / (m * m);
    return Rgb(sum / (m * m));
  };
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      Rgb neglected_fine, neglected_coarse;
      const Rgb fine = integrate(x, y, n, true, &neglected_fine);
      const Rgb coarse = integrate(x, y, n / 2, false, &neglected_coarse);
      for (int c = 0; c < 3; ++c) {
        const size_t i = (size_t(y) * camera.width + x) * 3 + c;
        ref.value[i] = fine[c];
        ref.bound[i] = std::abs(fine[c] - coarse[c]) + neglected_fine[c] + 1e-6 * std::abs(fine[c]);
      }
    }
  }
  return ref;
}

// Renders against a reference. A cell (pixel, channel) fails when
// |mean - reference| > z_max * SE + bound. z-scores (mean - reference) / SE are summarised over
// the cells with SE > 0. The global check, per channel: |Σ (mean - reference)| must stay within
// z_max sqrt(Σ SE²) + Σ bound, which catches a small bias shared by every pixel.
struct ReferenceComparison {
  int cells = 0;  // with SE > 0
  int failed_cells = 0;
  double max_abs_z = 0;
  double mean_z2 = 0;
  double max_bound_over_se = 0;  // how much the quadrature bound loosens the test
  Rgb global_z = Rgb::Zero();    // Σ diff / sqrt(Σ SE²)
  bool global_ok = true;
  std::string failures;  // the first few failing cells
};

inline ReferenceComparison CompareToReference(const RenderStatistics& s, const PixelReference& r,
                                              double z_max = 4.5) {
  ReferenceComparison out;
  Rgb sum_diff = Rgb::Zero(), sum_var = Rgb::Zero(), sum_bound = Rgb::Zero();
  double sum_z2 = 0;
  for (size_t i = 0; i < s.mean.size(); ++i) {
    const int c = static_cast<int>(i % 3);
    const double diff = s.mean[i] - r.value[i];
    const double se = s.standard_error[i];
    sum_diff[c] += diff;
    sum_var[c] += se * se;
    sum_bound[c] += r.bound[i];
    if (std::abs(diff) > z_max * se + r.bound[i]) {
      if (++out.failed_cells <= 8) {
        const int pixel = static_cast<int>(i / 3);
        char line[256];
        std::snprintf(line, sizeof(line),
                      "pixel (%d, %d) channel %d: render %.6g reference %.6g SE %.3g bound %.3g\n",
                      pixel % s.width, pixel / s.width, c, s.mean[i], r.value[i], se, r.bound[i]);
        out.failures += line;
      }
    }
    if (se > 0) {
      const double z = diff / se;
      ++out.cells;
      sum_z2 += z * z;
      out.max_abs_z = std::max(out.max_abs_z, std::abs(z));
      out.max_bound_over_se = std::max(out.max_bound_over_se, r.bound[i] / se);
    }
  }
  out.mean_z2 = out.cells > 0 ? sum_z2 / out.cells : 0;
  for (int c = 0; c < 3; ++c) {
    out.global_z[c] = sum_var[c] > 0 ? sum_diff[c] / std::sqrt(sum_var[c]) : 0;
    if (std::abs(sum_diff[c]) > z_max * std::sqrt(sum_var[c]) + sum_bound[c]) out.global_ok = false;
  }
  return out;
}

}  // namespace testing
}  // namespace ivory

#endif  // IVORY_TESTS_TEST_SCENES_H_
