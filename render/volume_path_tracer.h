// The volumetric path tracer of the teeth appearance model (ARCHITECTURE.md §3–§5): the image
// pass, the beauty pass, and the gradient pass (analytic per-path scores). One instance per
// scene; each Render* call parallelises internally over tiles and is bit-identical for any
// thread count.
#ifndef IVORY_RENDER_VOLUME_PATH_TRACER_H_
#define IVORY_RENDER_VOLUME_PATH_TRACER_H_

#include <Eigen/Core>
#include <memory>
#include <thread>
#include <vector>

#include "model/medium.h"
#include "model/parameter_layout.h"
#include "render/embree_scene.h"
#include "render/medium_state.h"
#include "render/path_sampler.h"
#include "render/path_score.h"
#include "render/pinhole_camera.h"
#include "render/renderer.h"

namespace ivory {

// The optical state at one volume scattering vertex, after the sigmoid blend of eq. 15–18.
struct ScatteringVertex {
  Eigen::Vector3d position;
  Region region;
  Rgb sigma_t;         // of the region (not blended)
  Rgb albedo;          // α_mix
  TwoLobePhase phase;  // β_mix, g_mix
  double blend = 1;    // l: 1 in enamel far from dentin, 0 deep in dentin
  double q = 0;        // signed distance to dentin, > 0 in enamel (valid when near_dentin)
  DentinClosestPoint closest;
  bool near_dentin = false;  // |q| < 8 s: l and its derivative are not constant
};

// The sigmoid blend l(q) of ARCHITECTURE.md §3, cut off at |q| = 8 s. It is rescaled so that it
// reaches exactly 0 and 1 at the cut-off (a change of at most 3.4e-4): l stays continuous,
// which finite-difference tests of the dentin shape need.
double BlendWeight(double q, double s);
double BlendWeightDerivative(double q, double s);  // dl/dq

// Whether the tooth's enamel and dentin share albedo and phase, so that the blend weight l
// changes no vertex's optical state (only how the gradient splits between the two media).
bool BlendIsInert(const Tooth& tooth);

// Contributions of a path binned by the number k of volume scattering vertices before (and
// including) the light connection. With every tooth medium at albedo 1, the image at a common
// albedo α is Σ_k bin_k α^k exactly (each volume vertex scales the path by α): the grid search
// of paper §7 renders once per (density, anisotropy) and evaluates every albedo from the bins.
struct AlbedoPowerTally {
  std::vector<Rgb> bins;  // bins[k], k = 0 .. max_order (longer paths fold into max_order)
  void Add(int k, const Rgb& contribution) {
    bins[std::min<int>(k, static_cast<int>(bins.size()) - 1)] += contribution;
  }
};

struct GradientPassOptions {
  // Use the image pass's random numbers (a biased gradient: for the bias test, and for
  // derivative tests of one fixed-seed estimator). Default: an independent stream.
  bool reuse_image_samples = false;
  // The dentin interface term (ARCHITECTURE.md §5): σs jumps at D, so moving D changes the
  // medium of the scattering vertices it sweeps past. Off only to measure the bias it removes.
  bool dentin_interface_term = true;
  // The term's continuation path (its in-scattered radiance beyond next-event estimation) is
  // traced with this probability and weighted by its inverse. Below 1 the pass is cheaper; the
  // dentin-weight derivative's variance x time (bench/gradient_bench,
  // BM_DentinWeightEfficiency) was no better at 1/2 and worse at 1/4 and 1/10, so 1.
  double interface_continuation_probability = 1;
  // The term's virtual vertex on D draws the numbers that the main path's next vertex draws
  // (its phase sample, roulette and continuation), so that its estimate of L_s(x_b) is
  // correlated with the main path's radiance beyond D. The transmittance term −Δσt L(x_b) and
  // the interface term α Δσt L_s(x_b) nearly cancel for high albedo (each is 10–80x their sum
  // on the synthetic incisor), so correlating them cuts the derivative's variance (1.7x on the
  // incisor, none on the two-region ball: README); either way the estimate is unbiased.
  // False: an independent stream there (the estimator before, to measure against).
  bool interface_common_random_numbers = true;
};

class VolumePathTracer : public Renderer {
 public:
  explicit VolumePathTracer(const Scene& scene);

  Image Render(int camera_index, int light_index, const RenderOptions& options,
               RenderStats* stats = nullptr) const override;

  // The image pass in double precision: radiance per pixel, row-major.
  std::vector<Rgb> RenderRadiance(int camera_index, int light_index, const RenderOptions& options,
                                  RenderStats* stats = nullptr) const;

  // Gradient pass: adds Σ_p adjoint_p · ∂C_p/∂x to *gradient (physical parameters in the
  // order of `layout`, which must be LayoutOf(scene)). `adjoint` has one RGB per pixel of the
  // camera (row-major), e.g. 2 (C − Cref) / M on valid pixels and 0 elsewhere.
  void RenderGradient(int camera_index, int light_index, const std::vector<Rgb>& adjoint,
                      const ParameterLayout& layout, const RenderOptions& options,
                      const GradientPassOptions& gradient_options, std::vector<double>* gradient,
                      RenderStats* stats = nullptr) const;

  // The gradient pass's sums tile by tile: (*tiles)[t] is tile t's (index, value) list, indices
  // ascending, empty for a tile not traced. RenderGradient adds them in tile order.
  using TileGradients = std::vector<std::vector<std::pair<int, double>>>;
  void RenderGradientByTile(int camera_index, int light_index, const std::vector<Rgb>& adjoint,
                            const ParameterLayout& layout, const RenderOptions& options,
                            const GradientPassOptions& gradient_options, TileGradients* tiles,
                            RenderStats* stats = nullptr) const;

  // Per-pixel Jacobian: row 3 (y W + x) + c is ∂C_{x,y,c}/∂x. Dense: for small P only. With
  // RenderOptions::traced_tiles, only the traced pixels' rows, in row-major pixel order.
  Eigen::MatrixXd RenderJacobian(int camera_index, int light_index, const ParameterLayout& layout,
                                 const RenderOptions& options,
                                 const GradientPassOptions& gradient_options) const;

  // One camera path's radiance estimate. With `sink`, also deposits the path's gradient.
  Rgb TracePath(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                const PointLight& light, const RenderOptions& options, PathSampler* sampler,
                uint64_t* rays, GradientSink* sink = nullptr,
                const ParameterLayout* layout = nullptr, AlbedoPowerTally* tally = nullptr) const;

  // Per pixel (row-major), the contributions binned by volume-vertex count (AlbedoPowerTally),
  // averaged over the samples: bins[pixel][k]. The image at albedo 1 is their sum.
  std::vector<std::vector<Rgb>> RenderAlbedoPowers(int camera_index, int light_index, int max_order,
                                                   const RenderOptions& options) const;

  // Transmittance, boundary factors included, from p towards `dir` over `distance`, starting
  // inside the surfaces of `state`. Zero when a diffuse surface blocks the segment. A segment
  // that starts on a surface names its triangle, so that it is not hit again at t ≈ 0. With
  // `score`, adds the segment's log-derivatives. `smooth_normals` (the beauty pass only): the
  // boundaries' Fresnel factors from the shading normals (BeautyNormal).
  Rgb ShadowTransmittance(const Eigen::Vector3d& p, const Eigen::Vector3d& dir, double distance,
                          MediumState state, uint64_t* rays, int start_geometry = -1,
                          int start_triangle = -1, PathScore* score = nullptr,
                          const ParameterLayout* layout = nullptr,
                          bool smooth_normals = false) const;

  // The vertex's optical state at p in `region`. `with_scores`: the gradient pass, which needs
  // the blend weight l and the closest dentin point even where the blend is inert.
  ScatteringVertex MakeScatteringVertex(const Region& region, const Eigen::Vector3d& p,
                                        bool with_scores) const;

  const EmbreeScene& embree() const { return embree_; }
  EmbreeScene* mutable_embree() { return &embree_; }
  const Scene& scene() const { return scene_; }

 private:
  // What each tile of a pass did: its Embree queries and the thread that traced it.
  struct TileLog {
    std::vector<uint64_t> rays;
    std::vector<std::thread::id> thread;
  };
  // Tiles of the camera's image, each traced by `trace_pixel(x, y, rays)` on TBB workers.
  template <class PixelFn>
  void ForEachPixelInTiles(const Camera& camera, const RenderOptions& options,
                           PixelFn&& trace_pixel, TileLog* tiles,
                           const std::function<void(int)>& end_of_tile) const;
  RenderOptions Resolve(const RenderOptions& options) const;
  // CHECKs that the pass's camera and light exist (an internal invariant: callers index photos
  // the loader resolved).
  void CheckIndices(int camera_index, int light_index) const;
  // The mean of a pixel's `spp` camera paths (one counter-based stream per sample); the sink and
  // tally, when given, receive every path's gradient or albedo powers (unscaled).
  Rgb TracePixel(const PinholeCamera& pinhole, const PointLight& light,
                 const RenderOptions& options, SamplingPass pass, uint64_t key, int x, int y,
                 uint64_t* rays, GradientSink* sink, const ParameterLayout* layout,
                 AlbedoPowerTally* tally) const;

  // Where a path starts: the camera (in air, depth 0) or, for the continuation of the dentin
  // interface term, a point on D inside the media the continuation's direction enters.
  struct PathStart {
    MediumState state;
    int last_geometry = -1, last_triangle = -1;
    int depth = 0;  // scattering vertices already on the path (max_depth counts from here)
    // A continuation of a path so far (the interface term's lockstep continuation): its hero
    // channel, weight f/p_hero and p_c/p_hero; hero −1: a new path, which draws its hero.
    int hero = -1;
    Rgb weight = Rgb::Ones();
    Rgb pdf_ratio = Rgb::Ones();
    // Light connections by equiangular MIS (RenderOptions::equiangular_light); false: one
    // connection from every scattering vertex.
    bool equiangular = false;
  };
  Rgb TraceFrom(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                const PathStart& start, const PointLight& light, const RenderOptions& options,
                PathSampler* sampler, uint64_t* rays, GradientSink* sink,
                const ParameterLayout* layout, AlbedoPowerTally* tally) const;
  // The dentin interface term of a path crossing D at `hit` (ARCHITECTURE.md §5, route b):
  // deposits W (σs,exited − σs,entered) L_s(x_b) ∂t_b/∂c_k, with W the path's (spectral-MIS)
  // weight at the crossing (`weight` / mean of `pdf_ratio`, hero channel `hero`) and L_s the
  // in-scattered radiance at a virtual vertex on D, estimated by next-event estimation and one
  // continuation path. `lockstep` is a copy of the main path's sampler positioned at the
  // numbers its next vertex will draw (GradientPassOptions::interface_common_random_numbers);
  // `independent` a forked stream of its own (the continuation probability's decision, and the
  // whole estimate when the common numbers are off). `dt_dc`: DentinCrossingRates.
  void DepositDentinInterfaceTerm(const SurfaceHit& hit, const Eigen::Vector3d& dir,
                                  const Eigen::Vector3d& dt_dc, const Region& exited,
                                  const Region& entered, const MediumState& before,
                                  const MediumState& after, const Rgb& weight, const Rgb& pdf_ratio,
                                  int hero, int depth, const PointLight& light,
                                  const RenderOptions& options, PathSampler* lockstep,
                                  PathSampler* independent, uint64_t* rays,
                                  const ParameterLayout& layout, GradientSink* sink) const;
  // The score that turns a deposit into its dentin-weight derivatives: ∂t_b/∂c_k per mode.
  PathScore DentinRates(int tooth, const Eigen::Vector3d& dt_dc,
                        const ParameterLayout& layout) const;
  // ∂t_b/∂c_k of a ray crossing D at `hit` (moving D's vertices by ΔB_k moves the hit);
  // false when the tooth has no modes or the ray grazes D.
  bool DentinCrossingRates(const SurfaceHit& hit, const Eigen::Vector3d& dir,
                           Eigen::Vector3d* dt_dc) const;

  // The beauty pass's normal at a dielectric boundary hit, for light leaving it towards `wo`:
  // the smooth shading normal (EmbreeScene::ShadingNormal) turned to wo's side of the surface.
  // `facing` is the geometric normal on that side (facing · wo > 0); it is returned instead
  // when `smooth` is false or the shading normal faces away from wo (at a coarse mesh's
  // silhouette), so that cos(wo, n) > 0 always holds for the Fresnel and GGX terms.
  Eigen::Vector3d BeautyNormal(const SurfaceHit& hit, const Eigen::Vector3d& facing,
                               const Eigen::Vector3d& wo, bool smooth) const;
  Rgb SigmaT(const Region& region) const;
  const Surface& BoundarySurface(int geometry) const;
  bool NextHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_max,
               int last_geometry, int last_triangle, SurfaceHit* hit, uint64_t* rays) const;

  // ---- Score terms (ARCHITECTURE.md §5 table).
  int SigmaTOffset(const Region& region, const ParameterLayout& layout) const;
  void ScoreSegment(const Region& region, double length, const ParameterLayout& layout,
                    PathScore* score) const;
  void ScoreBoundary(int geometry, const SurfaceHit& hit, const Rgb& absorption,
                     const ParameterLayout& layout, PathScore* score) const;
  // `dt_dc`: DentinCrossingRates of the crossing.
  void ScoreDentinCrossing(const SurfaceHit& hit, const Eigen::Vector3d& dt_dc,
                           const Region& exited, const Region& entered,
                           const ParameterLayout& layout, PathScore* score) const;
  void ScoreScattering(const ScatteringVertex& v, const Eigen::Vector3d& dl_dc,
                       const ParameterLayout& layout, PathScore* score) const;
  void ScorePhase(const ScatteringVertex& v, const Eigen::Vector3d& dl_dc, double mu,
                  const ParameterLayout& layout, PathScore* score) const;
  // ∂l/∂c_k at a vertex near the dentin (zero elsewhere).
  Eigen::Vector3d BlendWeightGradient(const ScatteringVertex& v) const;

  const Scene& scene_;
  EmbreeScene embree_;
  RegionResolver resolver_;
};

}  // namespace ivory

#endif  // IVORY_RENDER_VOLUME_PATH_TRACER_H_
