#include "render/volume_path_tracer.h"

#include <glog/logging.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>

#include "model/absorption_lookup.h"
#include "model/fresnel.h"
#include "model/frame.h"
#include "model/henyey_greenstein.h"
#include "render/pinhole_camera.h"

namespace ivory {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;
// Rays leave a surface at this distance (mm) to step over float self-intersections.
constexpr double kRayEpsilon = 1e-4;
// Boundary events per path before it is abandoned (guards against broken meshes).
constexpr int kMaxBoundaryEvents = 1024;
// The sigmoid blend is cut off at |q| = 8 s (ARCHITECTURE.md §3).
constexpr double kBlendCutoff = 8.0;
constexpr int kTileSize = 16;

double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

// Two-sided Lambertian: the hemisphere facing the arriving ray.
Eigen::Vector3d SampleCosineHemisphere(const Eigen::Vector3d& n, double u1, double u2) {
  const double r = std::sqrt(u1);
  const double phi = 2 * kPi * u2;
  Eigen::Vector3d t, b;
  BuildOrthonormalBasis(n, &t, &b);
  return (r * std::cos(phi) * t + r * std::sin(phi) * b + std::sqrt(std::max(0.0, 1 - u1)) * n)
      .normalized();
}

// GGX (Trowbridge–Reitz) microfacet distribution and Smith masking, for the beauty lobe.
double GgxD(double cos_h, double alpha) {
  const double a2 = alpha * alpha;
  const double d = cos_h * cos_h * (a2 - 1) + 1;
  return a2 / (kPi * d * d);
}
double GgxG1(double cos_v, double alpha) {
  const double a2 = alpha * alpha;
  return 2 * cos_v / (cos_v + std::sqrt(a2 + (1 - a2) * cos_v * cos_v));
}

}  // namespace

VolumePathTracer::VolumePathTracer(const Scene& scene)
    : scene_(scene), embree_(scene), resolver_(embree_) {}

Rgb VolumePathTracer::SigmaT(const Region& region) const {
  switch (region.kind) {
    case RegionKind::kEnamel: return scene_.teeth[region.object].enamel.sigma_t;
    case RegionKind::kDentin: return scene_.teeth[region.object].dentin.sigma_t;
    case RegionKind::kGums: return scene_.gums[region.object].medium.sigma_t;
    case RegionKind::kAir: break;
  }
  return Rgb::Zero();
}

const Surface& VolumePathTracer::BoundarySurface(int geometry) const {
  const GeometryInfo& info = embree_.info(geometry);
  if (info.kind == SurfaceKind::kGums) return scene_.gums[info.object].surface;
  return scene_.teeth[info.object].surface;
}

bool VolumePathTracer::NextHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                               double t_max, int last_geometry, int last_triangle,
                               SurfaceHit* hit, uint64_t* rays) const {
  double t_min = last_geometry >= 0 ? kRayEpsilon : 0.0;
  for (int attempt = 0; attempt < 4; ++attempt) {
    ++*rays;
    if (!embree_.Intersect(origin, dir, t_min, t_max, hit)) return false;
    // A float re-hit of the triangle we are leaving is not a new surface.
    if (hit->geometry == last_geometry && hit->triangle == last_triangle && hit->t < 1e-2) {
      t_min = hit->t + kRayEpsilon;
      continue;
    }
    return true;
  }
  return false;
}

ScatteringVertex VolumePathTracer::MakeScatteringVertex(const Region& region,
                                                        const Eigen::Vector3d& p) const {
  ScatteringVertex v;
  v.position = p;
  v.region = region;
  v.sigma_t = SigmaT(region);
  if (region.kind == RegionKind::kGums) {
    const Medium& m = scene_.gums[region.object].medium;
    v.albedo = m.albedo;
    v.phase = m.phase;
    return v;
  }
  const Tooth& tooth = scene_.teeth[region.object];
  const double s = scene_.render.blend_scale;
  const bool in_enamel = region.kind == RegionKind::kEnamel;
  const double sign = in_enamel ? 1.0 : -1.0;
  v.near_dentin =
      embree_.ClosestDentinPoint(region.object, p, kBlendCutoff * s, &v.closest);
  if (v.near_dentin) {
    v.q = sign * v.closest.distance;
    v.blend = Sigmoid(v.q / s);
  } else {
    v.q = sign * kBlendCutoff * s;
    v.blend = in_enamel ? 1.0 : 0.0;
  }
  const double l = v.blend;
  const Medium& e = tooth.enamel;
  const Medium& d = tooth.dentin;
  v.albedo = l * e.albedo + (1 - l) * d.albedo;
  v.phase.beta = l * e.phase.beta + (1 - l) * d.phase.beta;
  v.phase.g1 = l * e.phase.g1 + (1 - l) * d.phase.g1;
  v.phase.g2 = l * e.phase.g2 + (1 - l) * d.phase.g2;
  return v;
}

Rgb VolumePathTracer::ShadowTransmittance(const Eigen::Vector3d& p, const Eigen::Vector3d& dir,
                                          double distance, MediumState state,
                                          uint64_t* rays, int start_geometry,
                                          int start_triangle) const {
  Rgb transmittance = Rgb::Ones();
  Eigen::Vector3d origin = p;
  double remaining = distance;
  int last_geometry = start_geometry, last_triangle = start_triangle;
  Region region = resolver_.Resolve(state);
  for (int event = 0; event < kMaxBoundaryEvents; ++event) {
    SurfaceHit hit;
    const bool found =
        NextHit(origin, dir, remaining, last_geometry, last_triangle, &hit, rays);
    const double segment = found ? hit.t : remaining;
    if (region.kind != RegionKind::kAir) transmittance *= (-SigmaT(region) * segment).exp();
    if (!found) return transmittance;
    const GeometryInfo& info = embree_.info(hit.geometry);
    if (info.kind == SurfaceKind::kDiffuse) return Rgb::Zero();
    const double cos_dn = dir.dot(hit.normal);
    state.Set(hit.geometry, cos_dn < 0);
    const Region next = resolver_.Resolve(state);
    if (next != region && info.kind != SurfaceKind::kDentin) {
      const Surface& surface = BoundarySurface(hit.geometry);
      const double fresnel = FresnelDielectric(std::abs(cos_dn), surface.eta);
      transmittance *= (1 - fresnel) * SurfaceAbsorption(surface, hit.uv);
    }
    region = next;
    origin = hit.position;
    remaining -= hit.t;
    last_geometry = hit.geometry;
    last_triangle = hit.triangle;
    if (!(transmittance > 0).any()) return Rgb::Zero();
  }
  return Rgb::Zero();
}

Rgb VolumePathTracer::TracePath(const Eigen::Vector3d& camera_origin,
                                const Eigen::Vector3d& camera_direction,
                                const PointLight& light, const RenderOptions& options,
                                PathSampler* sampler, uint64_t* rays) const {
  Rgb radiance = Rgb::Zero();
  Rgb weight = Rgb::Ones();
  MediumState state;
  Eigen::Vector3d origin = camera_origin;
  Eigen::Vector3d dir = camera_direction;
  int last_geometry = -1, last_triangle = -1;
  int depth = 0;

  // Light connection shared by volume and diffuse vertices.
  auto to_light = [&](const Eigen::Vector3d& p, Eigen::Vector3d* wl, double* r) {
    *wl = light.position - p;
    *r = wl->norm();
    *wl /= *r;
  };
  // Russian roulette on the max channel of the weight; false: the path ends.
  auto survive_roulette = [&]() {
    if (depth < options.roulette_depth) return true;
    const double q = std::min(1.0, weight.maxCoeff());
    if (sampler->Next() >= q) return false;
    weight /= q;
    return true;
  };

  for (int event = 0; event < kMaxBoundaryEvents; ++event) {
    const Region region = resolver_.Resolve(state);
    SurfaceHit hit;
    const bool found = NextHit(origin, dir, kInfinity, last_geometry, last_triangle, &hit, rays);
    const double t_surface = found ? hit.t : kInfinity;

    // ---- Free flight: spectral MIS over channels, p(t) = (1/3) Σc σc e^{−σc t}.
    if (region.kind != RegionKind::kAir) {
      const Rgb sigma = SigmaT(region);
      const int channel = std::min(2, static_cast<int>(3 * sampler->Next()));
      const double t = -std::log1p(-sampler->Next()) / sigma[channel];
      if (t < t_surface) {
        const Rgb tr = (-sigma * t).exp();
        const double pdf = (sigma * tr).mean();
        const ScatteringVertex v = MakeScatteringVertex(region, origin + t * dir);
        weight *= v.albedo * sigma * tr / pdf;

        // ---- Next-event estimation to the point light.
        Eigen::Vector3d wl;
        double r;
        to_light(v.position, &wl, &r);
        const Rgb fp = EvalTwoLobe(v.phase, dir.dot(wl));
        const Rgb tl = ShadowTransmittance(v.position, wl, r, state, rays);
        radiance += weight * fp * tl * light.intensity / (r * r);

        if (++depth >= options.max_depth) break;
        // ---- Phase sampling: channel uniformly, then its two-lobe HG.
        const double u0 = sampler->Next(), u1 = sampler->Next();
        const double u2 = sampler->Next(), u3 = sampler->Next();
        const PhaseSample ps = SampleTwoLobe(v.phase, dir, u0, u1, u2, u3);
        weight *= ps.value / ps.pdf;
        if (!survive_roulette()) break;
        origin = v.position;
        dir = ps.direction;
        last_geometry = last_triangle = -1;
        continue;
      }
      const Rgb tr = (-sigma * t_surface).exp();
      weight *= tr / tr.mean();
    }
    if (!found) break;  // escaped to the black background

    const GeometryInfo& info = embree_.info(hit.geometry);
    last_geometry = hit.geometry;
    last_triangle = hit.triangle;
    origin = hit.position;
    const double cos_dn = dir.dot(hit.normal);

    // ---- Diffuse proxy (oral cavity, backdrop): two-sided Lambertian vertex.
    if (info.kind == SurfaceKind::kDiffuse) {
      const Rgb& albedo = scene_.diffuse[info.object].albedo;
      const Eigen::Vector3d n = cos_dn < 0 ? hit.normal : Eigen::Vector3d(-hit.normal);
      Eigen::Vector3d wl;
      double r;
      to_light(hit.position, &wl, &r);
      const double cos_l = n.dot(wl);
      if (cos_l > 0) {
        const Rgb tl =
            ShadowTransmittance(hit.position, wl, r, state, rays, hit.geometry, hit.triangle);
        radiance += weight * albedo / kPi * cos_l * tl * light.intensity / (r * r);
      }
      if (++depth >= options.max_depth) break;
      const double u0 = sampler->Next(), u1 = sampler->Next();
      dir = SampleCosineHemisphere(n, u0, u1);
      weight *= albedo;
      if (!survive_roulette()) break;
      continue;
    }

    // ---- Region boundaries: pass through unless the priority medium changes.
    MediumState next_state = state;
    next_state.Set(hit.geometry, cos_dn < 0);
    const Region next = resolver_.Resolve(next_state);
    if (next == region || info.kind == SurfaceKind::kDentin) {
      state = next_state;  // index-matched dentin interface, or a nested surface: no event
      continue;
    }

    // ---- Thin dielectric boundary: reflect with probability F, else go straight on.
    const Surface& surface = BoundarySurface(hit.geometry);
    const double fresnel = FresnelDielectric(std::abs(cos_dn), surface.eta);
    if (options.beauty) {
      // GGX reflection in place of the mirror: light connection, then a sampled microfacet.
      const Eigen::Vector3d n = cos_dn < 0 ? hit.normal : Eigen::Vector3d(-hit.normal);
      const Eigen::Vector3d wo = -dir;
      const double alpha = options.beauty_roughness;
      Eigen::Vector3d wl;
      double r;
      to_light(hit.position, &wl, &r);
      const double cos_o = n.dot(wo), cos_l = n.dot(wl);
      if (cos_l > 0 && cos_o > 0) {
        const Eigen::Vector3d h = (wo + wl).normalized();
        const double f = GgxD(n.dot(h), alpha) * GgxG1(cos_o, alpha) * GgxG1(cos_l, alpha) *
                         FresnelDielectric(std::abs(wl.dot(h)), surface.eta) /
                         (4 * cos_o * cos_l);
        const Rgb tl =
            ShadowTransmittance(hit.position, wl, r, state, rays, hit.geometry, hit.triangle);
        radiance += weight * f * cos_l * tl * light.intensity / (r * r);
      }
      if (sampler->Next() < fresnel) {
        // Sample h ∝ D(h) (n·h); reflect; weight F(wo·h)/F · G |wo·h| / (|n·wo| |n·h|).
        const double u0 = sampler->Next(), u1 = sampler->Next();
        const double cos_h = std::sqrt((1 - u0) / (1 + (alpha * alpha - 1) * u0));
        const Eigen::Vector3d h = DirectionAround(n, cos_h, 2 * kPi * u1);
        const double cos_oh = wo.dot(h);
        const Eigen::Vector3d wi = 2 * cos_oh * h - wo;
        const double cos_i = n.dot(wi);
        if (cos_oh <= 0 || cos_i <= 0) break;
        weight *= FresnelDielectric(cos_oh, surface.eta) / fresnel * GgxG1(cos_o, alpha) *
                  GgxG1(cos_i, alpha) * cos_oh / (cos_o * cos_h);
        dir = wi;
        continue;
      }
    } else if (sampler->Next() < fresnel) {
      dir = dir - 2 * cos_dn * hit.normal;  // weight F / F
      continue;
    }
    weight *= SurfaceAbsorption(surface, hit.uv);  // (1 − F) a / (1 − F)
    state = next_state;
  }
  return radiance;
}

Image VolumePathTracer::Render(int camera_index, int light_index, const RenderOptions& options_in,
                               RenderStats* stats) const {
  CHECK_GE(camera_index, 0);
  CHECK_LT(camera_index, static_cast<int>(scene_.cameras.size()));
  CHECK_GE(light_index, 0);
  CHECK_LT(light_index, static_cast<int>(scene_.lights.size()));
  RenderOptions options = options_in;
  if (options.spp <= 0) options.spp = scene_.render.spp;
  if (options.max_depth < 0) options.max_depth = scene_.render.max_depth;
  if (options.seed == 0) options.seed = scene_.render.seed;

  const Camera& camera = scene_.cameras[camera_index];
  const PinholeCamera pinhole(camera);
  const PointLight& light = scene_.lights[light_index];
  const int tiles_x = (camera.width + kTileSize - 1) / kTileSize;
  const int tiles_y = (camera.height + kTileSize - 1) / kTileSize;
  const int num_tiles = tiles_x * tiles_y;
  const SamplingPass pass = options.beauty ? SamplingPass::kBeauty : SamplingPass::kImage;
  // Photos of one capture get independent streams.
  const uint64_t photo_key = (uint64_t(camera_index) << 48) | (uint64_t(light_index) << 32);

  Image image(camera.width, camera.height, 3);
  std::vector<uint64_t> tile_rays(num_tiles, 0);
  std::mutex progress_mutex;
  int tiles_done = 0;
  const auto start = std::chrono::steady_clock::now();

  auto render_tile = [&](int tile) {
    const int x0 = (tile % tiles_x) * kTileSize, y0 = (tile / tiles_x) * kTileSize;
    const int x1 = std::min(x0 + kTileSize, camera.width);
    const int y1 = std::min(y0 + kTileSize, camera.height);
    uint64_t rays = 0;
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) {
        const uint64_t pixel = uint64_t(y) * camera.width + x;
        Rgb sum = Rgb::Zero();
        for (int s = 0; s < options.spp; ++s) {
          PathSampler sampler(options.seed, pass, photo_key | pixel, s);
          const double px = x + sampler.Next(), py = y + sampler.Next();
          sum += TracePath(pinhole.center(), pinhole.Direction(px, py), light, options, &sampler,
                           &rays);
        }
        sum /= options.spp;
        for (int c = 0; c < 3; ++c) image.at(x, y, c) = static_cast<float>(sum[c]);
      }
    }
    tile_rays[tile] = rays;
    if (options.progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      options.progress(++tiles_done, num_tiles);
    }
  };

  const int threads = options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, num_tiles, 1),
                      [&](const tbb::blocked_range<int>& range) {
                        for (int t = range.begin(); t != range.end(); ++t) render_tile(t);
                      });
  });

  if (stats) {
    stats->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    stats->paths = uint64_t(camera.width) * camera.height * options.spp;
    stats->rays = 0;
    for (uint64_t r : tile_rays) stats->rays += r;
  }
  return image;
}

}  // namespace ivory
