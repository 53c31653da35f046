// The volumetric path tracer of the teeth appearance model (ARCHITECTURE.md §3–§4): image pass
// and beauty pass. One instance per scene; Render() may be called from one thread at a time and
// parallelises internally over tiles.
#ifndef IVORY_RENDER_VOLUME_PATH_TRACER_H_
#define IVORY_RENDER_VOLUME_PATH_TRACER_H_

#include <memory>

#include "model/medium.h"
#include "render/embree_scene.h"
#include "render/medium_state.h"
#include "render/path_sampler.h"
#include "render/renderer.h"

namespace ivory {

// The optical state at one volume scattering vertex, after the sigmoid blend of eq. 15–18.
struct ScatteringVertex {
  Eigen::Vector3d position;
  Region region;
  Rgb sigma_t;        // of the region (not blended)
  Rgb albedo;         // α_mix
  TwoLobePhase phase;  // β_mix, g_mix
  double blend = 1;   // l: 1 in enamel far from dentin, 0 deep in dentin
  double q = 0;       // signed distance to dentin (clamped to ±8s), > 0 in enamel
  DentinClosestPoint closest;  // valid when |q| < 8s
  bool near_dentin = false;
};

class VolumePathTracer : public Renderer {
 public:
  explicit VolumePathTracer(const Scene& scene);

  Image Render(int camera_index, int light_index, const RenderOptions& options,
               RenderStats* stats = nullptr) const override;

  // One camera path's contribution (radiance estimate) for image point (px, py).
  Rgb TracePath(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                const PointLight& light, const RenderOptions& options, PathSampler* sampler,
                uint64_t* rays) const;

  // Transmittance, boundary factors included, from p towards `dir` over `distance`, starting
  // inside the surfaces of `state`. Zero when a diffuse surface blocks the segment. A segment
  // that starts on a surface names its triangle, so that it is not hit again at t ≈ 0.
  Rgb ShadowTransmittance(const Eigen::Vector3d& p, const Eigen::Vector3d& dir, double distance,
                          MediumState state, uint64_t* rays, int start_geometry = -1,
                          int start_triangle = -1) const;

  ScatteringVertex MakeScatteringVertex(const Region& region, const Eigen::Vector3d& p) const;

  const EmbreeScene& embree() const { return embree_; }
  EmbreeScene* mutable_embree() { return &embree_; }
  const Scene& scene() const { return scene_; }

 private:
  Rgb SigmaT(const Region& region) const;
  const Surface& BoundarySurface(int geometry) const;
  bool NextHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_max,
               int last_geometry, int last_triangle, SurfaceHit* hit, uint64_t* rays) const;

  const Scene& scene_;
  EmbreeScene embree_;
  RegionResolver resolver_;
};

}  // namespace ivory

#endif  // IVORY_RENDER_VOLUME_PATH_TRACER_H_
