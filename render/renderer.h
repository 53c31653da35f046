// The renderer: one Embree scene of a capture, and the image and beauty passes of the
// volumetric path tracer (ARCHITECTURE.md §3–§4).
#ifndef IVORY_RENDER_RENDERER_H_
#define IVORY_RENDER_RENDERER_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "data/image.h"
#include "data/scene.h"

namespace ivory {

// The passes trace an image in square tiles of this many pixels, numbered row-major over the
// image (the last row and column of tiles may be partial); a pass can be limited to some of
// them (RenderOptions::traced_tiles), which the distributed solve shares out.
constexpr int kRenderTileSize = 16;
int RenderTileCount(int width, int height);
// Chunks of an image's tiles for the distributed solve: n = ceil(tiles / chunk_tiles) of them
// when the image has more than chunk_tiles tiles (else, or for chunk_tiles <= 0, one), chunk c
// the tiles t with t mod n = c (interleaved, so that chunks cost alike).
int RenderChunkCount(int width, int height, int chunk_tiles);
// The tile of pixel (x, y) of an image `width` pixels wide.
inline int RenderTileOf(int x, int y, int width) {
  return (y / kRenderTileSize) * ((width + kRenderTileSize - 1) / kRenderTileSize) +
         x / kRenderTileSize;
}

struct RenderOptions {
  int spp = 0;          // samples per pixel; 0: the scene's render.spp
  int max_depth = -1;   // scattering vertices; -1: the scene's render.max_depth
  uint64_t seed = 0;    // 0: the scene's render.seed
  int threads = 0;      // 0: every core
  bool beauty = false;  // GGX rough-dielectric highlights in place of the delta reflection
  double beauty_roughness = 0.12;  // GGX alpha of the beauty lobe
  // Beauty: the enamel's and gums' smooth shading normals (interpolated vertex normals) for the
  // highlight and the Fresnel terms; false: the facets' geometric normals, as the other passes.
  bool beauty_smooth_normals = true;
  int roulette_depth = 5;  // Russian roulette from this many scattering vertices on
  // Every medium segment connects to the light once, from the vertex its flight scatters at or,
  // when the flight passes, from an equiangular point (MIS of the two; render/
  // equiangular_sampling.h), in every pass but the fixed-proposal one; false: from the
  // scattering vertices only.
  bool equiangular_light = true;
  // The first numbers of each path stratified over the pixel's samples (PathSampler); false:
  // every number independent (the estimator is unbiased either way).
  bool stratified = true;
  // Fixed-proposal sampling (ARCHITECTURE.md §7, for derivative tests): free flights from one
  // constant proposal extinction in every medium, isotropic directions, boundary branches with
  // probability 1/2, no Russian roulette. With a fixed seed the estimate is then a smooth
  // function of every parameter.
  bool fixed_proposal = false;
  double proposal_sigma_t = 0.5;  // 1/mm
  // When set (one entry per tile), only the tiles t with (*traced_tiles)[t] != 0 are traced;
  // the other pixels stay zero and add no gradient. Each pixel's estimate does not depend on
  // which tiles are traced.
  const std::vector<char>* traced_tiles = nullptr;
  // Called from the rendering threads, serialised, after each finished tile.
  std::function<void(int tiles_done, int tiles_total)> progress;
  // Called on the tracing thread as each tile begins, outside any lock (instrumentation: the
  // thread-usage test blocks in it until a second thread has begun a tile).
  std::function<void(int tile)> tile_begins;
};

struct RenderStats {
  double seconds = 0;
  uint64_t paths = 0;    // camera paths traced
  uint64_t rays = 0;     // Embree queries (intersections and occlusion segments)
  int threads_used = 0;  // distinct OS threads that traced at least one tile
};

class Renderer {
 public:
  // Builds the Embree scene of every mesh of `scene`. The scene must outlive the renderer.
  // Returns nullptr and sets *error when the scene cannot be rendered (no cameras, ...).
  static std::unique_ptr<Renderer> Create(const Scene& scene, std::string* error);
  virtual ~Renderer() = default;

  // Renders the view of cameras[camera_index] lit by lights[light_index] alone: linear RGB,
  // the camera's resolution, box-filtered pixel means. Bit-identical for any thread count.
  virtual Image Render(int camera_index, int light_index, const RenderOptions& options,
                       RenderStats* stats = nullptr) const = 0;
};

}  // namespace ivory

#endif  // IVORY_RENDER_RENDERER_H_
