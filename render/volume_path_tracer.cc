#include "render/volume_path_tracer.h"

#include <glog/logging.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <mutex>
#include <thread>
#include <tuple>

#include "model/absorption_lookup.h"
#include "model/constants.h"
#include "model/frame.h"
#include "model/fresnel.h"
#include "model/henyey_greenstein.h"
#include "render/equiangular_sampling.h"
#include "render/pinhole_camera.h"

namespace ivory {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Rays leave a surface at this distance (mm) to step over float self-intersections.
constexpr double kRayEpsilon = 1e-4;
// Boundary events per path before it is abandoned (guards against broken meshes).
constexpr int kMaxBoundaryEvents = 1024;
// Crossings a shadow ray gathers from one traversal (a ray through the jaw crosses a few teeth).
constexpr int kShadowHitCapacity = 32;
// The sigmoid blend is cut off at |q| = 8 s (ARCHITECTURE.md §3).
constexpr double kBlendCutoff = 8.0;
constexpr int kTileSize = kRenderTileSize;

// The tiles that a pass traces, ascending (RenderOptions::traced_tiles).
std::vector<int> TracedTiles(const Camera& camera, const RenderOptions& options) {
  const int num_tiles = RenderTileCount(camera.width, camera.height);
  if (options.traced_tiles) {
    CHECK_EQ(static_cast<int>(options.traced_tiles->size()), num_tiles)
        << "traced_tiles: one entry per tile of the " << camera.width << "x" << camera.height
        << " image";
  }
  std::vector<int> tiles;
  for (int t = 0; t < num_tiles; ++t) {
    if (!options.traced_tiles || (*options.traced_tiles)[t]) tiles.push_back(t);
  }
  return tiles;
}

// Pixels in the tiles that a pass traces.
uint64_t TracedPixels(const Camera& camera, const RenderOptions& options) {
  const int tiles_x = (camera.width + kTileSize - 1) / kTileSize;
  uint64_t pixels = 0;
  for (int tile : TracedTiles(camera, options)) {
    const int x0 = (tile % tiles_x) * kTileSize, y0 = (tile / tiles_x) * kTileSize;
    pixels +=
        uint64_t(std::min(kTileSize, camera.width - x0)) * std::min(kTileSize, camera.height - y0);
  }
  return pixels;
}

double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }
constexpr double kIsotropicPdf = 1.0 / (4.0 * kPi);

Eigen::Vector3d SampleSphere(double u1, double u2) {
  const double z = 1 - 2 * u1;
  const double r = std::sqrt(std::max(0.0, 1 - z * z));
  const double phi = 2 * kPi * u2;
  return {r * std::cos(phi), r * std::sin(phi), z};
}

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

// RenderOptions::equiangular_light, which the fixed-proposal mode (isotropic, memoryless
// proposals for derivative tests) does without.
bool ConnectsByEquiangularMis(const RenderOptions& options) {
  return options.equiangular_light && !options.fixed_proposal;
}

}  // namespace

double BlendWeight(double q, double s) {
  if (q >= kBlendCutoff * s) return 1.0;
  if (q <= -kBlendCutoff * s) return 0.0;
  const double lo = Sigmoid(-kBlendCutoff), hi = Sigmoid(kBlendCutoff);
  return (Sigmoid(q / s) - lo) / (hi - lo);
}

double BlendWeightDerivative(double q, double s) {
  if (std::abs(q) >= kBlendCutoff * s) return 0.0;
  const double lo = Sigmoid(-kBlendCutoff), hi = Sigmoid(kBlendCutoff);
  const double l = Sigmoid(q / s);
  return l * (1 - l) / (s * (hi - lo));
}

bool BlendIsInert(const Tooth& tooth) {
  const Medium& e = tooth.enamel;
  const Medium& d = tooth.dentin;
  return (e.albedo == d.albedo).all() && (e.phase.beta == d.phase.beta).all() &&
         (e.phase.g1 == d.phase.g1).all() && (e.phase.g2 == d.phase.g2).all();
}

VolumePathTracer::VolumePathTracer(const Scene& scene)
    : scene_(scene), embree_(scene), resolver_(embree_) {
  // Every scattering vertex in a tooth queries its dentin at the blend's cut-off radius.
  if (scene_.render.blend_scale > 0) {
    embree_.EnableDentinCandidateGrids(kBlendCutoff * scene_.render.blend_scale);
  }
}

Rgb VolumePathTracer::SigmaT(const Region& region) const {
  switch (region.kind) {
    case RegionKind::kEnamel:
      return scene_.teeth[region.object].enamel.sigma_t;
    case RegionKind::kDentin:
      return scene_.teeth[region.object].dentin.sigma_t;
    case RegionKind::kGums:
      return scene_.gums[region.object].medium.sigma_t;
    case RegionKind::kAir:
      break;
  }
  return Rgb::Zero();
}

const Surface& VolumePathTracer::BoundarySurface(int geometry) const {
  const GeometryInfo& info = embree_.info(geometry);
  if (info.kind == SurfaceKind::kGums) return scene_.gums[info.object].surface;
  return scene_.teeth[info.object].surface;
}

Eigen::Vector3d VolumePathTracer::BeautyNormal(const SurfaceHit& hit, const Eigen::Vector3d& facing,
                                               const Eigen::Vector3d& wo, bool smooth) const {
  if (!smooth) return facing;
  const Eigen::Vector3d shading = embree_.ShadingNormal(hit);
  // Outward vertex normals turn the way the geometric normal turns.
  const Eigen::Vector3d n = facing.dot(hit.normal) > 0 ? shading : Eigen::Vector3d(-shading);
  return n.dot(wo) > 0 ? n : facing;
}

bool VolumePathTracer::NextHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                               double t_max, int last_geometry, int last_triangle, SurfaceHit* hit,
                               uint64_t* rays) const {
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
                                                        const Eigen::Vector3d& p,
                                                        bool with_scores) const {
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
  const Medium& e = tooth.enamel;
  const Medium& d = tooth.dentin;
  // Enamel and dentin that share albedo and phase make the blend inert: l changes nothing
  // the image sees, only how the gradient splits ∂/∂α and ∂/∂(β, g) between the two media. The
  // image pass then skips the closest-point query, and both passes take the shared values
  // unmixed, so that their images stay bit-identical.
  const bool inert = BlendIsInert(tooth);
  if (inert) {
    v.albedo = e.albedo;
    v.phase = e.phase;
    v.blend = in_enamel ? 1.0 : 0.0;
    if (!with_scores) return v;
  }
  v.near_dentin = embree_.ClosestDentinPoint(region.object, p, kBlendCutoff * s, &v.closest);
  v.q = (in_enamel ? 1.0 : -1.0) * (v.near_dentin ? v.closest.distance : kBlendCutoff * s);
  v.blend = BlendWeight(v.q, s);
  if (inert) return v;
  const double l = v.blend;
  v.albedo = l * e.albedo + (1 - l) * d.albedo;
  v.phase.beta = l * e.phase.beta + (1 - l) * d.phase.beta;
  v.phase.g1 = l * e.phase.g1 + (1 - l) * d.phase.g1;
  v.phase.g2 = l * e.phase.g2 + (1 - l) * d.phase.g2;
  return v;
}

// ---------------------------------------------------------------------------------------------
// Score terms: ∂ ln ψ / ∂θ of each interaction (ARCHITECTURE.md §5).
// ---------------------------------------------------------------------------------------------

int VolumePathTracer::SigmaTOffset(const Region& region, const ParameterLayout& layout) const {
  switch (region.kind) {
    case RegionKind::kEnamel:
      return layout.ToothMedium(region.object, false, MediumParameter::kSigmaT);
    case RegionKind::kDentin:
      return layout.ToothMedium(region.object, true, MediumParameter::kSigmaT);
    case RegionKind::kGums:
      return layout.GumsMedium(region.object, MediumParameter::kSigmaT);
    case RegionKind::kAir:
      break;
  }
  return -1;
}

void VolumePathTracer::ScoreSegment(const Region& region, double length,
                                    const ParameterLayout& layout, PathScore* score) const {
  if (region.kind == RegionKind::kAir || length <= 0) return;
  score->AddRgb(SigmaTOffset(region, layout), Rgb::Constant(-length));  // T = e^{−σ t}
}

void VolumePathTracer::ScoreBoundary(int geometry, const SurfaceHit& hit, const Rgb& absorption,
                                     const ParameterLayout& layout, PathScore* score) const {
  const GeometryInfo& info = embree_.info(geometry);
  const Surface& surface = BoundarySurface(geometry);
  const int base = info.kind == SurfaceKind::kGums ? layout.GumsAbsorption(info.object)
                                                   : layout.ToothAbsorption(info.object);
  if (surface.texture.empty()) {
    score->AddRgb(base, absorption.inverse());  // ∂ ln a / ∂a
    return;
  }
  const TexelWeights tw = BilinearTexelWeights(surface.texture, hit.uv);
  for (int k = 0; k < 4; ++k) {
    if (tw.weight[k] != 0) score->AddRgb(base + 3 * tw.index[k], tw.weight[k] / absorption);
  }
}

bool VolumePathTracer::DentinCrossingRates(const SurfaceHit& hit, const Eigen::Vector3d& dir,
                                           Eigen::Vector3d* dt_dc) const {
  const DentinBlendShape& shape = embree_.blend_shape(embree_.info(hit.geometry).object);
  if (shape.num_modes() == 0) return false;
  const double n_dot_w = hit.normal.dot(dir);
  if (n_dot_w == 0) return false;
  const Eigen::Vector3i& tri = embree_.mesh(hit.geometry).triangles[hit.triangle];
  dt_dc->setZero();
  for (int k = 0; k < shape.num_modes(); ++k) {
    // δt_b = (n · Σ b_i δv_i) / (n · ω), δv_i = ΔB_{k,i} δc_k.
    double d = 0;
    for (int i = 0; i < 3; ++i) d += hit.b[i] * hit.normal.dot(shape.delta(k, tri[i]));
    (*dt_dc)[k] = d / n_dot_w;
  }
  return true;
}

void VolumePathTracer::ScoreDentinCrossing(const SurfaceHit& hit, const Eigen::Vector3d& dt_dc,
                                           const Region& exited, const Region& entered,
                                           const ParameterLayout& layout, PathScore* score) const {
  const Rgb dsigma = SigmaT(entered) - SigmaT(exited);  // ∂ ln T / ∂t_b
  if ((dsigma == 0).all()) return;
  const int tooth = embree_.info(hit.geometry).object;
  const int modes = embree_.blend_shape(tooth).num_modes();
  for (int k = 0; k < modes; ++k) {
    score->AddScalar(layout.ToothDentinWeights(tooth) + k, dsigma * dt_dc[k]);
  }
}

void VolumePathTracer::DepositDentinInterfaceTerm(
    const SurfaceHit& hit, const Eigen::Vector3d& dir, const Eigen::Vector3d& dt_dc,
    const Region& exited, const Region& entered, const MediumState& before,
    const MediumState& after, const Rgb& weight, const Rgb& pdf_ratio, int hero, int depth,
    const PointLight& light, const RenderOptions& options, PathSampler* lockstep,
    PathSampler* independent, uint64_t* rays, const ParameterLayout& layout,
    GradientSink* sink) const {
  // On D itself q = 0, so l = 1/2 from either side: α_mix and the phase are continuous there
  // and only σt jumps, σs,exited − σs,entered = α_mix (σt,exited − σt,entered).
  const int tooth = embree_.info(hit.geometry).object;
  const Medium& e = scene_.teeth[tooth].enamel;
  const Medium& d = scene_.teeth[tooth].dentin;
  const Rgb albedo = 0.5 * (e.albedo + d.albedo);
  const Rgb jump = albedo * (SigmaT(exited) - SigmaT(entered));
  const Rgb prefix = weight / pdf_ratio.mean();
  if ((jump * prefix == 0).all()) return;
  TwoLobePhase phase;
  phase.beta = 0.5 * (e.phase.beta + d.phase.beta);
  phase.g1 = 0.5 * (e.phase.g1 + d.phase.g1);
  phase.g2 = 0.5 * (e.phase.g2 + d.phase.g2);
  // A direction leaving x_b is in the medium on its side of D.
  const double side = dir.dot(hit.normal);
  auto state_towards = [&](const Eigen::Vector3d& w) {
    return (w.dot(hit.normal) < 0) == (side < 0) ? after : before;
  };

  // ---- Next-event estimation at the virtual vertex (prefix-weighted) ...
  Eigen::Vector3d wl = light.position - hit.position;
  const double r = wl.norm();
  wl /= r;
  Rgb term = prefix * EvalTwoLobe(phase, dir.dot(wl)) *
             ShadowTransmittance(hit.position, wl, r, state_towards(wl), rays, hit.geometry,
                                 hit.triangle) *
             light.intensity / (r * r);
  // ... plus one continuation path, traced with probability p (weight 1/p: unbiased).
  const double p_continue = sink->interface_continuation_probability;
  if (depth + 1 >= options.max_depth || p_continue <= 0) {
    sink->Deposit(jump * term, DentinRates(tooth, dt_dc, layout));
    return;
  }
  const bool common = sink->interface_common_random_numbers;
  // The decision draws from the independent stream, so that the lockstep numbers stay aligned
  // with the main path's (the independent estimator drew it first, as before).
  const bool go = (common && p_continue >= 1) || independent->Next() < p_continue;
  PathStart start;
  start.last_geometry = hit.geometry;
  start.last_triangle = hit.triangle;
  start.depth = depth + 1;
  Eigen::Vector3d next_dir;
  if (go && common) {
    // The continuation of the path itself, drawn as the main path draws its next vertex: the
    // hero channel's phase sample (path-level spectral MIS carried on), roulette, then flights
    // from the same numbers, so that it tracks the main path's continuation beyond D.
    PathSampler* s = lockstep;
    const double u0 = (hero + 0.5) / 3.0, u1 = s->Next(), u2 = s->Next(), u3 = s->Next();
    Rgb w = weight / p_continue, ratio = pdf_ratio;
    if (options.fixed_proposal) {
      next_dir = SampleSphere(u2, u3);
      w *= EvalTwoLobe(phase, dir.dot(next_dir)) / kIsotropicPdf;
    } else {
      const PhaseSample ps = SampleTwoLobe(phase, dir, u0, u1, u2, u3);
      w *= ps.value / ps.value[hero];
      ratio *= ps.value / ps.value[hero];
      next_dir = ps.direction;
    }
    bool survives = true;
    if (!options.fixed_proposal && depth + 1 >= options.roulette_depth) {
      const double q = std::min(1.0, (w / ratio.mean()).maxCoeff());
      survives = s->Next() < q;
      w /= q;
    }
    if (survives) {
      start.state = state_towards(next_dir);
      start.equiangular = ConnectsByEquiangularMis(options);
      start.hero = hero;
      start.weight = w;
      start.pdf_ratio = ratio;
      term += TraceFrom(hit.position, next_dir, start, light, options, s, rays, nullptr, nullptr,
                        nullptr);
    }
  } else if (go) {
    // An independent path from x_b: the channel mixture of the phase, its own hero.
    PathSampler* s = independent;
    Rgb direction_weight;
    const double u0 = s->Next(), u1 = s->Next();
    const double u2 = s->Next(), u3 = s->Next();
    if (options.fixed_proposal) {
      next_dir = SampleSphere(u2, u3);
      direction_weight = EvalTwoLobe(phase, dir.dot(next_dir)) / kIsotropicPdf;
    } else {
      const PhaseSample ps = SampleTwoLobe(phase, dir, u0, u1, u2, u3);
      next_dir = ps.direction;
      direction_weight = ps.value / ps.pdf;
    }
    start.state = state_towards(next_dir);
    start.equiangular = ConnectsByEquiangularMis(options);
    term += prefix * direction_weight / p_continue *
            TraceFrom(hit.position, next_dir, start, light, options, s, rays, nullptr, nullptr,
                      nullptr);
  }
  sink->Deposit(jump * term, DentinRates(tooth, dt_dc, layout));
}

PathScore VolumePathTracer::DentinRates(int tooth, const Eigen::Vector3d& dt_dc,
                                        const ParameterLayout& layout) const {
  PathScore rates;
  const int modes = embree_.blend_shape(tooth).num_modes();
  for (int k = 0; k < modes; ++k) {
    rates.AddScalar(layout.ToothDentinWeights(tooth) + k, Rgb::Constant(dt_dc[k]));
  }
  return rates;
}

Eigen::Vector3d VolumePathTracer::BlendWeightGradient(const ScatteringVertex& v) const {
  Eigen::Vector3d dl_dc = Eigen::Vector3d::Zero();
  if (!v.near_dentin || v.region.kind == RegionKind::kGums) return dl_dc;
  const DentinBlendShape& shape = embree_.blend_shape(v.region.object);
  const double dl_dq = BlendWeightDerivative(v.q, scene_.render.blend_scale);
  if (shape.num_modes() == 0 || dl_dq == 0 || v.closest.distance <= 0) return dl_dc;
  // ∂q/∂v_i = −b_i n̂, n̂ = sign (p − x*) / |p − x*| (ARCHITECTURE.md §5, appendix A).
  const double sign = v.region.kind == RegionKind::kEnamel ? 1.0 : -1.0;
  const Eigen::Vector3d n_hat = sign * v.closest.direction;
  const int geometry = embree_.dentin_geometry(v.region.object);
  const Eigen::Vector3i& tri = embree_.mesh(geometry).triangles[v.closest.triangle];
  for (int k = 0; k < shape.num_modes(); ++k) {
    double dq = 0;
    for (int i = 0; i < 3; ++i) dq -= v.closest.b[i] * n_hat.dot(shape.delta(k, tri[i]));
    dl_dc[k] = dl_dq * dq;
  }
  return dl_dc;
}

void VolumePathTracer::ScoreScattering(const ScatteringVertex& v, const Eigen::Vector3d& dl_dc,
                                       const ParameterLayout& layout, PathScore* score) const {
  // σ_s = α_mix σ_t,region.
  score->AddRgb(SigmaTOffset(v.region, layout), v.sigma_t.inverse());
  const Rgb inv_albedo = (v.albedo > 0).select(v.albedo.inverse(), Rgb::Zero());
  if (v.region.kind == RegionKind::kGums) {
    score->AddRgb(layout.GumsMedium(v.region.object, MediumParameter::kAlbedo), inv_albedo);
    return;
  }
  const int t = v.region.object;
  const double l = v.blend;
  if (l != 0) score->AddRgb(layout.ToothMedium(t, false, MediumParameter::kAlbedo), l * inv_albedo);
  if (l != 1) {
    score->AddRgb(layout.ToothMedium(t, true, MediumParameter::kAlbedo), (1 - l) * inv_albedo);
  }
  if (dl_dc.squaredNorm() > 0) {
    const Rgb dln_dl = (scene_.teeth[t].enamel.albedo - scene_.teeth[t].dentin.albedo) * inv_albedo;
    for (int k = 0; k < 3; ++k)
      score->AddScalar(layout.ToothDentinWeights(t) + k, dln_dl * dl_dc[k]);
  }
}

void VolumePathTracer::ScorePhase(const ScatteringVertex& v, const Eigen::Vector3d& dl_dc,
                                  double mu, const ParameterLayout& layout,
                                  PathScore* score) const {
  const TwoLobeLogDerivatives d = TwoLobeLogGradient(v.phase, mu);
  if (v.region.kind == RegionKind::kGums) {
    const int g = v.region.object;
    score->AddRgb(layout.GumsMedium(g, MediumParameter::kBeta), d.d_beta);
    score->AddRgb(layout.GumsMedium(g, MediumParameter::kG1), d.d_g1);
    score->AddRgb(layout.GumsMedium(g, MediumParameter::kG2), d.d_g2);
    return;
  }
  const int t = v.region.object;
  const double l = v.blend;
  for (const bool dentin : {false, true}) {
    const double w = dentin ? 1 - l : l;
    if (w == 0) continue;
    score->AddRgb(layout.ToothMedium(t, dentin, MediumParameter::kBeta), w * d.d_beta);
    score->AddRgb(layout.ToothMedium(t, dentin, MediumParameter::kG1), w * d.d_g1);
    score->AddRgb(layout.ToothMedium(t, dentin, MediumParameter::kG2), w * d.d_g2);
  }
  if (dl_dc.squaredNorm() > 0) {
    const TwoLobePhase& pe = scene_.teeth[t].enamel.phase;
    const TwoLobePhase& pd = scene_.teeth[t].dentin.phase;
    const Rgb dln_dl =
        d.d_beta * (pe.beta - pd.beta) + d.d_g1 * (pe.g1 - pd.g1) + d.d_g2 * (pe.g2 - pd.g2);
    for (int k = 0; k < 3; ++k)
      score->AddScalar(layout.ToothDentinWeights(t) + k, dln_dl * dl_dc[k]);
  }
}

// ---------------------------------------------------------------------------------------------
// Shadow segments
// ---------------------------------------------------------------------------------------------

Rgb VolumePathTracer::ShadowTransmittance(const Eigen::Vector3d& p, const Eigen::Vector3d& dir,
                                          double distance, MediumState state, uint64_t* rays,
                                          int start_geometry, int start_triangle, PathScore* score,
                                          const ParameterLayout* layout,
                                          bool smooth_normals) const {
  Rgb transmittance = Rgb::Ones();
  Eigen::Vector3d origin = p;
  double remaining = distance;
  int last_geometry = start_geometry, last_triangle = start_triangle;
  Region region = resolver_.Resolve(state);
  // Every crossing from one traversal, nearest first (more than the buffer holds: one
  // nearest-hit query per crossing, as NextHit does). The walk below skips what NextHit's
  // restarts from each crossing skip: hits within kRayEpsilon of the last crossing, and a float
  // re-hit of the triangle just crossed.
  EmbreeScene::RawHit raw[kShadowHitCapacity];
  ++*rays;
  const int gathered = embree_.IntersectAll(p, dir, start_geometry >= 0 ? kRayEpsilon : 0.0,
                                            distance, raw, kShadowHitCapacity);
  if (gathered > 1) {
    std::sort(raw, raw + gathered, [](const EmbreeScene::RawHit& a, const EmbreeScene::RawHit& b) {
      return std::tie(a.t, a.geometry, a.triangle) < std::tie(b.t, b.geometry, b.triangle);
    });
  }
  int next_raw = 0;
  double crossed = 0;  // distance from p of the last crossing
  auto next_hit = [&](SurfaceHit* hit) {
    if (gathered < 0)
      return NextHit(origin, dir, remaining, last_geometry, last_triangle, hit, rays);
    while (next_raw < gathered) {
      const EmbreeScene::RawHit& h = raw[next_raw++];
      if (last_geometry >= 0 && h.t - crossed <= kRayEpsilon) continue;
      if (static_cast<int>(h.geometry) == last_geometry &&
          static_cast<int>(h.triangle) == last_triangle && h.t - crossed < 1e-2) {
        continue;
      }
      embree_.RefineHit(p, dir, h, hit);
      const double t = hit->t;
      hit->t = t - crossed;
      crossed = t;
      return true;
    }
    return false;
  };
  for (int event = 0; event < kMaxBoundaryEvents; ++event) {
    SurfaceHit hit;
    const bool found = next_hit(&hit);
    const double segment = found ? hit.t : remaining;
    if (region.kind != RegionKind::kAir) {
      transmittance *= (-SigmaT(region) * segment).exp();
      if (score) ScoreSegment(region, segment, *layout, score);
    }
    if (!found) return transmittance;
    const GeometryInfo& info = embree_.info(hit.geometry);
    if (info.kind == SurfaceKind::kDiffuse) return Rgb::Zero();
    const double cos_dn = dir.dot(hit.normal);
    state.Set(hit.geometry, cos_dn < 0);
    const Region next = resolver_.Resolve(state);
    if (next != region) {
      if (info.kind == SurfaceKind::kDentin) {
        Eigen::Vector3d dt_dc;
        if (score && DentinCrossingRates(hit, dir, &dt_dc)) {
          ScoreDentinCrossing(hit, dt_dc, region, next, *layout, score);
        }
      } else {
        const Surface& surface = BoundarySurface(hit.geometry);
        double cos_f = std::abs(cos_dn);
        if (smooth_normals) {
          const Eigen::Vector3d facing = cos_dn < 0 ? hit.normal : Eigen::Vector3d(-hit.normal);
          cos_f = BeautyNormal(hit, facing, -dir, true).dot(-dir);
        }
        const double fresnel = FresnelDielectric(cos_f, surface.eta);
        const Rgb a = SurfaceAbsorption(surface, hit.uv);
        transmittance *= (1 - fresnel) * a;
        if (score) ScoreBoundary(hit.geometry, hit, a, *layout, score);
      }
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

// ---------------------------------------------------------------------------------------------
// Camera paths
// ---------------------------------------------------------------------------------------------

Rgb VolumePathTracer::TracePath(const Eigen::Vector3d& camera_origin,
                                const Eigen::Vector3d& camera_direction, const PointLight& light,
                                const RenderOptions& options, PathSampler* sampler, uint64_t* rays,
                                GradientSink* sink, const ParameterLayout* layout,
                                AlbedoPowerTally* tally) const {
  PathStart start;
  start.equiangular = ConnectsByEquiangularMis(options);
  return TraceFrom(camera_origin, camera_direction, start, light, options, sampler, rays, sink,
                   layout, tally);
}

Rgb VolumePathTracer::TraceFrom(const Eigen::Vector3d& start_origin,
                                const Eigen::Vector3d& start_direction, const PathStart& start,
                                const PointLight& light, const RenderOptions& options,
                                PathSampler* sampler, uint64_t* rays, GradientSink* sink,
                                const ParameterLayout* layout, AlbedoPowerTally* tally) const {
  Rgb radiance = Rgb::Zero();
  // Spectral MIS at the level of the whole path (the one-sample balance heuristic over the
  // channel that drives every chromatic sampling decision, as in pbrt-v4's volumetric path
  // tracer): `weight` is f / p_hero, `pdf_ratio` holds p_c / p_hero for every channel c, and a
  // contribution is weighted by f / ((1/3) Σc p_c). Mixing channels per event instead
  // (p(t) = (1/3) Σc σc e^{−σc t} at every flight) multiplies per-event ratios of up to 3 along
  // long paths in chromatic media, and renders dominated by fireflies.
  Rgb weight = start.weight;
  Rgb pdf_ratio = start.pdf_ratio;
  const int hero =
      start.hero >= 0 ? start.hero : std::min(2, static_cast<int>(3 * sampler->Next()));
  MediumState state = start.state;
  Eigen::Vector3d origin = start_origin;
  Eigen::Vector3d dir = start_direction;
  int last_geometry = start.last_geometry, last_triangle = start.last_triangle;
  int depth = start.depth;
  int interface_terms = 0;  // forks of the sampler for the dentin interface term
  int volume_vertices = 0;  // for the albedo-power tally
  const bool fixed = options.fixed_proposal;
  // The beauty pass's shading normals at the dielectric boundaries (BeautyNormal).
  const bool smooth_normals = options.beauty && options.beauty_smooth_normals;
  // Scores of the path so far (S_k) and of the current light connection (s_k^NEE).
  PathScore path_score, nee_score;
  PathScore* path = sink ? &path_score : nullptr;
  PathScore* nee = sink ? &nee_score : nullptr;
  // Fixed-proposal mode: the sampled free path carries across surfaces without an event
  // (memoryless proposal), so that moving the dentin surface never re-draws a flight.
  double carried_flight = -1;

  // Adds L_k to the radiance and, in the gradient pass, L_k (S_k + s_k^NEE) to the sink.
  auto mis_weight = [&]() -> Rgb { return weight / pdf_ratio.mean(); };
  // `vertices` bins it in the albedo-power tally (an equiangular connection's vertex is one more
  // than the path's).
  auto contribute = [&](const Rgb& contribution, int vertices) {
    radiance += contribution;
    if (tally) tally->Add(vertices, contribution);
    if (sink) {
      sink->Deposit(contribution, path_score);
      sink->Deposit(contribution, nee_score);
    }
  };
  auto to_light = [&](const Eigen::Vector3d& p, Eigen::Vector3d* wl, double* r) {
    *wl = light.position - p;
    *r = wl->norm();
    *wl /= *r;
  };
  // Next-event estimation from the medium vertex v, reached along `dir`: the phase towards the
  // light, the shadow transmittance and the inverse square, times `mis` (the prefix's weight and
  // the connection's MIS). In the gradient pass `own_scores` adds the connection's scores beyond
  // the path's before the phase's (an equiangular point's segment and vertex).
  auto connect_vertex = [&](const ScatteringVertex& v, const Eigen::Vector3d& dl_dc, const Rgb& mis,
                            int vertices, auto&& own_scores) {
    Eigen::Vector3d wl;
    double r;
    to_light(v.position, &wl, &r);
    const double mu_l = dir.dot(wl);
    if (nee) {
      nee->Clear();
      own_scores();
      ScorePhase(v, dl_dc, mu_l, *layout, nee);
    }
    const Rgb fp = EvalTwoLobe(v.phase, mu_l);
    const Rgb tl =
        ShadowTransmittance(v.position, wl, r, state, rays, -1, -1, nee, layout, smooth_normals);
    contribute(mis * fp * tl * light.intensity / (r * r), vertices);
  };
  // Russian roulette on the max channel of the weight; false: the path ends. The fixed-
  // proposal mode keeps every path (its weights must not decide the path).
  auto survive_roulette = [&]() {
    if (fixed || depth < options.roulette_depth) return true;
    const double q = std::min(1.0, mis_weight().maxCoeff());
    if (sampler->Next() >= q) return false;
    weight /= q;
    return true;
  };

  for (int event = 0; event < kMaxBoundaryEvents; ++event) {
    if (!(weight != 0).any()) break;
    const Region region = resolver_.Resolve(state);
    SurfaceHit hit;
    const bool found = NextHit(origin, dir, kInfinity, last_geometry, last_triangle, &hit, rays);
    const double t_surface = found ? hit.t : kInfinity;

    // ---- Free flight: the hero channel's σ e^{−σ t} (path-level spectral MIS, above).
    if (region.kind != RegionKind::kAir) {
      const Rgb sigma = SigmaT(region);
      const double sigma_sample = fixed ? options.proposal_sigma_t : sigma[hero];
      double t;
      if (fixed && carried_flight >= 0) {
        t = carried_flight;
      } else {
        t = -std::log1p(-sampler->Next()) / sigma_sample;
      }
      carried_flight = -1;

      // ---- Light connection of the segment: the flight's vertex, or an equiangular point.
      // Every medium segment connects to the light once: from the vertex its flight scatters
      // at, or, when the flight passes [0, t_surface], from a point drawn ∝ 1/|x − light|²
      // (EquiangularSegment). The flight's outcome selects the technique, so the balance
      // heuristic's mixture per channel is σc e^{−σc t} + e^{−σc t_surface} p_eq(t), inside the
      // hero MIS above: a connection is f over (1/3) Σc P_c,prefix (that mixture).
      const Rgb weight_in = weight, ratio_in = pdf_ratio;
      EquiangularSegment segment;  // empty (invalid) unless the pass connects by MIS
      if (start.equiangular && found) {
        segment = EquiangularSegment(origin, dir, light.position, t_surface);
      }
      const bool light_mis = segment.Valid();
      const Rgb p_pass_channels = (-sigma * t_surface).exp();
      // Drawn on every segment, whether the flight passes or not: the numbers after it stay
      // aligned with those of a render at nearby parameters (finite differences with common
      // numbers) and with the dentin interface term's lockstep continuation.
      const double u_equiangular = start.equiangular ? sampler->Next() : 0;
      // f of the segment up to t_at (σs e^{−σt}) over the mixture, times the prefix's weight.
      auto segment_mis = [&](double t_at, const Rgb& albedo) -> Rgb {
        const Rgb tr_at = (-sigma * t_at).exp();
        return weight_in * albedo * sigma * tr_at /
               (ratio_in * (sigma * tr_at + p_pass_channels * segment.Pdf(t_at))).mean();
      };

      if (t < t_surface) {
        const Rgb tr = (-sigma * t).exp();
        const double pdf = sigma_sample * std::exp(-sigma_sample * t);
        const ScatteringVertex v = MakeScatteringVertex(region, origin + t * dir, path != nullptr);
        weight *= v.albedo * sigma * tr / pdf;
        if (!fixed) pdf_ratio *= sigma * tr / pdf;
        ++volume_vertices;
        Eigen::Vector3d dl_dc = Eigen::Vector3d::Zero();
        if (path) {
          dl_dc = BlendWeightGradient(v);
          ScoreSegment(region, t, *layout, path);
          ScoreScattering(v, dl_dc, *layout, path);
        }

        // ---- Next-event estimation to the point light.
        connect_vertex(v, dl_dc, light_mis ? segment_mis(t, v.albedo) : mis_weight(),
                       volume_vertices, [] {});

        if (++depth >= options.max_depth) break;
        // ---- Phase sampling: the hero channel's two-lobe HG (or isotropic).
        const double u0 = (hero + 0.5) / 3.0, u1 = sampler->Next();
        const double u2 = sampler->Next(), u3 = sampler->Next();
        Eigen::Vector3d next_dir;
        if (fixed) {
          next_dir = SampleSphere(u2, u3);
          weight *= EvalTwoLobe(v.phase, dir.dot(next_dir)) / kIsotropicPdf;
        } else {
          const PhaseSample ps = SampleTwoLobe(v.phase, dir, u0, u1, u2, u3);
          weight *= ps.value / ps.value[hero];
          pdf_ratio *= ps.value / ps.value[hero];
          next_dir = ps.direction;
        }
        if (path) ScorePhase(v, dl_dc, dir.dot(next_dir), *layout, path);
        if (!survive_roulette()) break;
        origin = v.position;
        dir = next_dir;
        last_geometry = last_triangle = -1;
        continue;
      }
      if (light_mis) {
        const double t_eq = segment.Sample(u_equiangular);
        const ScatteringVertex v =
            MakeScatteringVertex(region, origin + t_eq * dir, nee != nullptr);
        const Eigen::Vector3d dl_dc = nee ? BlendWeightGradient(v) : Eigen::Vector3d::Zero();
        // Its score beyond the path's: the segment to t_eq, the vertex, then (as a vertex
        // connection's) the phase towards the light and the shadow segments; the MIS weights
        // are sampling choices and carry no score.
        connect_vertex(v, dl_dc, segment_mis(t_eq, v.albedo), volume_vertices + 1, [&] {
          ScoreSegment(region, t_eq, *layout, nee);
          ScoreScattering(v, dl_dc, *layout, nee);
        });
      }
      const Rgb tr = p_pass_channels;  // e^{−σ t_surface}
      const double p_pass = std::exp(-sigma_sample * t_surface);
      weight *= tr / p_pass;
      if (!fixed) pdf_ratio *= tr / p_pass;
      if (path) ScoreSegment(region, t_surface, *layout, path);
      if (fixed) carried_flight = t - t_surface;
    }
    if (!found) break;  // escaped to the black background

    const GeometryInfo& info = embree_.info(hit.geometry);
    last_geometry = hit.geometry;
    last_triangle = hit.triangle;
    origin = hit.position;
    const double cos_dn = dir.dot(hit.normal);

    // ---- Diffuse proxy (oral cavity, backdrop): two-sided Lambertian vertex.
    if (info.kind == SurfaceKind::kDiffuse) {
      carried_flight = -1;
      const Rgb& albedo = scene_.diffuse[info.object].albedo;
      const int albedo_offset = layout ? layout->DiffuseAlbedo(info.object) : -1;
      const Rgb inv_albedo = (albedo > 0).select(albedo.inverse(), Rgb::Zero());
      const Eigen::Vector3d n = cos_dn < 0 ? hit.normal : Eigen::Vector3d(-hit.normal);
      Eigen::Vector3d wl;
      double r;
      to_light(hit.position, &wl, &r);
      const double cos_l = n.dot(wl);
      if (cos_l > 0) {
        if (nee) {
          nee->Clear();
          nee->AddRgb(albedo_offset, inv_albedo);
        }
        const Rgb tl = ShadowTransmittance(hit.position, wl, r, state, rays, hit.geometry,
                                           hit.triangle, nee, layout, smooth_normals);
        contribute(mis_weight() * albedo / kPi * cos_l * tl * light.intensity / (r * r),
                   volume_vertices);
      }
      if (++depth >= options.max_depth) break;
      const double u0 = sampler->Next(), u1 = sampler->Next();
      dir = SampleCosineHemisphere(n, u0, u1);
      weight *= albedo;
      if (path) path->AddRgb(albedo_offset, inv_albedo);
      if (!survive_roulette()) break;
      continue;
    }

    // ---- Region boundaries: pass through unless the priority medium changes.
    MediumState next_state = state;
    next_state.Set(hit.geometry, cos_dn < 0);
    const Region next = resolver_.Resolve(next_state);
    if (next == region) {
      state = next_state;  // a surface nested in a higher-priority medium: no event
      continue;
    }
    if (info.kind == SurfaceKind::kDentin) {
      // Index-matched: the medium changes, nothing else; its position moves with c.
      // Both shape terms of the crossing are proportional to the σt jump; ∂t_b/∂c once for both.
      // (One fork index per crossing, whether or not it has a term: streams as before.)
      const int fork_index = path && sink->dentin_interface_term ? interface_terms++ : -1;
      Eigen::Vector3d dt_dc;
      if (path && (SigmaT(next) != SigmaT(region)).any() && DentinCrossingRates(hit, dir, &dt_dc)) {
        ScoreDentinCrossing(hit, dt_dc, region, next, *layout, path);
        if (fork_index >= 0) {
          PathSampler independent = sampler->Fork(fork_index);
          // The main path's next numbers: the flight it draws in the entered medium (none in
          // fixed-proposal mode, whose flight carries across D) and the segment's equiangular
          // number, then its vertex's.
          PathSampler lockstep = *sampler;
          if (!fixed) lockstep.Next();
          if (start.equiangular) lockstep.Next();  // the segment's equiangular number
          DepositDentinInterfaceTerm(hit, dir, dt_dc, region, next, state, next_state, weight,
                                     pdf_ratio, hero, depth, light, options, &lockstep,
                                     &independent, rays, *layout, sink);
        }
      }
      state = next_state;
      continue;
    }
    carried_flight = -1;  // a boundary event ends the flight

    // ---- Thin dielectric boundary: reflect with probability F, else go straight on.
    const Surface& surface = BoundarySurface(hit.geometry);
    if (options.beauty) {
      // GGX reflection in place of the mirror: light connection, then a sampled microfacet,
      // both about the smooth shading normal n; F, and with it the choice between reflection
      // and transmission, too. The geometric normal ng still decides which side of the surface
      // a direction lies on: the light and the reflected ray must stay on wo's side of the
      // facet itself (pbrt's and Mitsuba's rule), or they would pass through it.
      const Eigen::Vector3d ng = cos_dn < 0 ? hit.normal : Eigen::Vector3d(-hit.normal);
      const Eigen::Vector3d wo = -dir;
      const Eigen::Vector3d n = BeautyNormal(hit, ng, wo, smooth_normals);  // n · wo > 0
      const double alpha = options.beauty_roughness;
      const double cos_o = n.dot(wo);
      const double fresnel = FresnelDielectric(cos_o, surface.eta);
      Eigen::Vector3d wl;
      double r;
      to_light(hit.position, &wl, &r);
      const double cos_l = n.dot(wl);
      if (cos_l > 0 && ng.dot(wl) > 0) {
        const Eigen::Vector3d h = (wo + wl).normalized();
        const double f = GgxD(n.dot(h), alpha) * GgxG1(cos_o, alpha) * GgxG1(cos_l, alpha) *
                         FresnelDielectric(std::abs(wl.dot(h)), surface.eta) / (4 * cos_o * cos_l);
        const Rgb tl = ShadowTransmittance(hit.position, wl, r, state, rays, hit.geometry,
                                           hit.triangle, nullptr, nullptr, smooth_normals);
        radiance += mis_weight() * f * cos_l * tl * light.intensity / (r * r);
      }
      if (sampler->Next() < fresnel) {
        // Sample h ∝ D(h) (n·h); reflect; weight F(wo·h)/F · G |wo·h| / (|n·wo| |n·h|).
        const double u0 = sampler->Next(), u1 = sampler->Next();
        const double cos_h = std::sqrt((1 - u0) / (1 + (alpha * alpha - 1) * u0));
        const Eigen::Vector3d h = DirectionAround(n, cos_h, 2 * kPi * u1);
        const double cos_oh = wo.dot(h);
        const Eigen::Vector3d wi = 2 * cos_oh * h - wo;
        const double cos_i = n.dot(wi);
        if (cos_oh <= 0 || cos_i <= 0 || ng.dot(wi) <= 0) break;
        weight *= FresnelDielectric(cos_oh, surface.eta) / fresnel * GgxG1(cos_o, alpha) *
                  GgxG1(cos_i, alpha) * cos_oh / (cos_o * cos_h);
        dir = wi;
        continue;
      }
    } else {
      const double fresnel = FresnelDielectric(std::abs(cos_dn), surface.eta);
      const double p_reflect = fixed ? 0.5 : fresnel;
      if (sampler->Next() < p_reflect) {
        dir = dir - 2 * cos_dn * hit.normal;
        weight *= fresnel / p_reflect;
        continue;
      }
      weight *= (1 - fresnel) / (1 - p_reflect);
    }
    const Rgb a = SurfaceAbsorption(surface, hit.uv);
    weight *= a;
    if (path) ScoreBoundary(hit.geometry, hit, a, *layout, path);
    state = next_state;
  }
  return radiance;
}

// ---------------------------------------------------------------------------------------------
// Passes over an image
// ---------------------------------------------------------------------------------------------

void VolumePathTracer::CheckIndices(int camera_index, int light_index) const {
  CHECK(camera_index >= 0 && camera_index < static_cast<int>(scene_.cameras.size()))
      << "camera index " << camera_index << " of " << scene_.cameras.size();
  CHECK(light_index >= 0 && light_index < static_cast<int>(scene_.lights.size()))
      << "light index " << light_index << " of " << scene_.lights.size();
}

RenderOptions VolumePathTracer::Resolve(const RenderOptions& options_in) const {
  RenderOptions options = options_in;
  if (options.spp <= 0) options.spp = scene_.render.spp;
  if (options.max_depth < 0) options.max_depth = scene_.render.max_depth;
  if (options.seed == 0) options.seed = scene_.render.seed;
  return options;
}

template <class PixelFn>
void VolumePathTracer::ForEachPixelInTiles(const Camera& camera, const RenderOptions& options,
                                           PixelFn&& trace_pixel, TileLog* tiles,
                                           const std::function<void(int)>& end_of_tile) const {
  const int tiles_x = (camera.width + kTileSize - 1) / kTileSize;
  const int num_tiles = RenderTileCount(camera.width, camera.height);
  const std::vector<int> traced = TracedTiles(camera, options);
  tiles->rays.assign(num_tiles, 0);
  tiles->thread.assign(num_tiles, std::thread::id());
  std::mutex progress_mutex;
  int tiles_done = 0;
  auto render_tile = [&](int tile) {
    if (options.tile_begins) options.tile_begins(tile);
    const int x0 = (tile % tiles_x) * kTileSize, y0 = (tile / tiles_x) * kTileSize;
    const int x1 = std::min(x0 + kTileSize, camera.width);
    const int y1 = std::min(y0 + kTileSize, camera.height);
    uint64_t rays = 0;
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) trace_pixel(x, y, &rays);
    }
    tiles->rays[tile] = rays;
    tiles->thread[tile] = std::this_thread::get_id();
    if (end_of_tile) end_of_tile(tile);
    if (options.progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      options.progress(++tiles_done, static_cast<int>(traced.size()));
    }
  };
  const int threads =
      options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, static_cast<int>(traced.size()), 1),
                      [&](const tbb::blocked_range<int>& range) {
                        for (int k = range.begin(); k != range.end(); ++k) render_tile(traced[k]);
                      });
  });
}

namespace {

// Photos of one capture get independent streams.
uint64_t PixelKey(int camera_index, int light_index, int x, int y, int width) {
  return (uint64_t(camera_index) << 48) | (uint64_t(light_index) << 32) | (uint64_t(y) * width + x);
}

template <class TileLog>
void FillStats(const std::chrono::steady_clock::time_point& start, uint64_t paths,
               const TileLog& tiles, RenderStats* stats) {
  if (!stats) return;
  stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  stats->paths = paths;
  stats->rays = 0;
  for (uint64_t r : tiles.rays) stats->rays += r;
  std::vector<std::thread::id> threads;  // of the tiles traced (the others keep the null id)
  for (const std::thread::id& id : tiles.thread) {
    if (id != std::thread::id()) threads.push_back(id);
  }
  std::sort(threads.begin(), threads.end());
  stats->threads_used =
      static_cast<int>(std::unique(threads.begin(), threads.end()) - threads.begin());
}

}  // namespace

Rgb VolumePathTracer::TracePixel(const PinholeCamera& pinhole, const PointLight& light,
                                 const RenderOptions& options, SamplingPass pass, uint64_t key,
                                 int x, int y, uint64_t* rays, GradientSink* sink,
                                 const ParameterLayout* layout, AlbedoPowerTally* tally) const {
  Rgb sum = Rgb::Zero();
  for (int s = 0; s < options.spp; ++s) {
    PathSampler sampler(options.seed, pass, key, s, options.stratified ? options.spp : 0);
    const double px = x + sampler.Next(), py = y + sampler.Next();  // box filter
    sum += TracePath(pinhole.center(), pinhole.Direction(px, py), light, options, &sampler, rays,
                     sink, layout, tally);
  }
  return sum / options.spp;
}

Image VolumePathTracer::Render(int camera_index, int light_index, const RenderOptions& options,
                               RenderStats* stats) const {
  const Camera& camera = scene_.cameras[camera_index];
  const std::vector<Rgb> radiance = RenderRadiance(camera_index, light_index, options, stats);
  Image image(camera.width, camera.height, 3);
  for (size_t p = 0; p < radiance.size(); ++p) {
    for (int c = 0; c < 3; ++c) image.pixels[3 * p + c] = static_cast<float>(radiance[p][c]);
  }
  return image;
}

std::vector<Rgb> VolumePathTracer::RenderRadiance(int camera_index, int light_index,
                                                  const RenderOptions& options_in,
                                                  RenderStats* stats) const {
  CheckIndices(camera_index, light_index);
  const RenderOptions options = Resolve(options_in);
  const Camera& camera = scene_.cameras[camera_index];
  const PinholeCamera pinhole(camera);
  const PointLight& light = scene_.lights[light_index];
  const SamplingPass pass = options.beauty ? SamplingPass::kBeauty : SamplingPass::kImage;
  const auto start = std::chrono::steady_clock::now();

  std::vector<Rgb> image(size_t(camera.width) * camera.height, Rgb::Zero());
  auto trace_pixel = [&](int x, int y, uint64_t* rays) {
    const uint64_t key = PixelKey(camera_index, light_index, x, y, camera.width);
    image[size_t(y) * camera.width + x] =
        TracePixel(pinhole, light, options, pass, key, x, y, rays, nullptr, nullptr, nullptr);
  };
  TileLog tile_log;
  ForEachPixelInTiles(camera, options, trace_pixel, &tile_log, nullptr);
  FillStats(start, TracedPixels(camera, options) * options.spp, tile_log, stats);
  return image;
}

void VolumePathTracer::RenderGradient(int camera_index, int light_index,
                                      const std::vector<Rgb>& adjoint,
                                      const ParameterLayout& layout, const RenderOptions& options,
                                      const GradientPassOptions& gradient_options,
                                      std::vector<double>* gradient, RenderStats* stats) const {
  CHECK_EQ(static_cast<int>(gradient->size()), layout.size());
  TileGradients tile_gradients;
  RenderGradientByTile(camera_index, light_index, adjoint, layout, options, gradient_options,
                       &tile_gradients, stats);
  for (const auto& tile : tile_gradients) {
    for (const auto& [index, value] : tile) (*gradient)[index] += value;
  }
}

void VolumePathTracer::RenderGradientByTile(int camera_index, int light_index,
                                            const std::vector<Rgb>& adjoint,
                                            const ParameterLayout& layout,
                                            const RenderOptions& options_in,
                                            const GradientPassOptions& gradient_options,
                                            TileGradients* tile_gradients,
                                            RenderStats* stats) const {
  CheckIndices(camera_index, light_index);
  const RenderOptions options = Resolve(options_in);
  const Camera& camera = scene_.cameras[camera_index];
  CHECK_EQ(adjoint.size(), size_t(camera.width) * camera.height)
      << "adjoint image and camera resolution differ";
  const PinholeCamera pinhole(camera);
  const PointLight& light = scene_.lights[light_index];
  const SamplingPass pass =
      gradient_options.reuse_image_samples ? SamplingPass::kImage : SamplingPass::kGradient;
  const auto start = std::chrono::steady_clock::now();

  // Per-thread dense accumulators; each tile flushes its own sorted (index, value) list, which
  // the callers sum in tile order, so the result does not depend on the thread count.
  tbb::enumerable_thread_specific<GradientAccumulator> accumulators(
      [&] { return GradientAccumulator(layout.size()); });
  tile_gradients->assign(RenderTileCount(camera.width, camera.height), {});

  auto trace_pixel = [&](int x, int y, uint64_t* rays) {
    const Rgb& w = adjoint[size_t(y) * camera.width + x];
    if ((w == 0).all()) return;  // nothing to differentiate: skip the pixel's paths
    GradientSink sink;
    sink.dentin_interface_term = gradient_options.dentin_interface_term;
    sink.interface_continuation_probability = gradient_options.interface_continuation_probability;
    sink.interface_common_random_numbers = gradient_options.interface_common_random_numbers;
    sink.adjoint = w / options.spp;
    sink.accumulator = &accumulators.local();
    const uint64_t key = PixelKey(camera_index, light_index, x, y, camera.width);
    TracePixel(pinhole, light, options, pass, key, x, y, rays, &sink, &layout, nullptr);
  };
  TileLog tile_log;
  ForEachPixelInTiles(camera, options, trace_pixel, &tile_log,
                      [&](int tile) { accumulators.local().Flush(&(*tile_gradients)[tile]); });
  FillStats(start, TracedPixels(camera, options) * options.spp, tile_log, stats);
}

std::vector<std::vector<Rgb>> VolumePathTracer::RenderAlbedoPowers(
    int camera_index, int light_index, int max_order, const RenderOptions& options_in) const {
  CheckIndices(camera_index, light_index);
  const RenderOptions options = Resolve(options_in);
  const Camera& camera = scene_.cameras[camera_index];
  const PinholeCamera pinhole(camera);
  const PointLight& light = scene_.lights[light_index];
  std::vector<std::vector<Rgb>> bins(size_t(camera.width) * camera.height,
                                     std::vector<Rgb>(max_order + 1, Rgb::Zero()));
  auto trace_pixel = [&](int x, int y, uint64_t* rays) {
    AlbedoPowerTally tally;
    tally.bins.assign(max_order + 1, Rgb::Zero());
    const uint64_t key = PixelKey(camera_index, light_index, x, y, camera.width);
    TracePixel(pinhole, light, options, SamplingPass::kImage, key, x, y, rays, nullptr, nullptr,
               &tally);
    for (Rgb& b : tally.bins) b /= options.spp;
    bins[size_t(y) * camera.width + x] = std::move(tally.bins);
  };
  TileLog tile_log;
  ForEachPixelInTiles(camera, options, trace_pixel, &tile_log, nullptr);
  return bins;
}

Eigen::MatrixXd VolumePathTracer::RenderJacobian(
    int camera_index, int light_index, const ParameterLayout& layout,
    const RenderOptions& options_in, const GradientPassOptions& gradient_options) const {
  CheckIndices(camera_index, light_index);
  const RenderOptions options = Resolve(options_in);
  const Camera& camera = scene_.cameras[camera_index];
  const PinholeCamera pinhole(camera);
  const PointLight& light = scene_.lights[light_index];
  const SamplingPass pass =
      gradient_options.reuse_image_samples ? SamplingPass::kImage : SamplingPass::kGradient;
  // Row block r is the r-th traced pixel in row-major order (every pixel without traced_tiles).
  std::vector<int> block_of(size_t(camera.width) * camera.height, -1);
  int blocks = 0;
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      if (!options.traced_tiles || (*options.traced_tiles)[RenderTileOf(x, y, camera.width)]) {
        block_of[size_t(y) * camera.width + x] = blocks++;
      }
    }
  }
  Eigen::MatrixXd jacobian = Eigen::MatrixXd::Zero(3 * Eigen::Index(blocks), layout.size());
  auto trace_pixel = [&](int x, int y, uint64_t* rays) {
    Eigen::Matrix<double, 3, Eigen::Dynamic> rows =
        Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, layout.size());
    GradientSink sink;
    sink.dentin_interface_term = gradient_options.dentin_interface_term;
    sink.interface_continuation_probability = gradient_options.interface_continuation_probability;
    sink.interface_common_random_numbers = gradient_options.interface_common_random_numbers;
    sink.rows = &rows;
    const uint64_t key = PixelKey(camera_index, light_index, x, y, camera.width);
    TracePixel(pinhole, light, options, pass, key, x, y, rays, &sink, &layout, nullptr);
    const Eigen::Index row = 3 * Eigen::Index(block_of[size_t(y) * camera.width + x]);
    jacobian.middleRows(row, 3) = rows / options.spp;  // pixels own disjoint rows
  };
  TileLog tile_log;
  ForEachPixelInTiles(camera, options, trace_pixel, &tile_log, nullptr);
  return jacobian;
}

}  // namespace ivory
