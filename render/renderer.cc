#include "render/renderer.h"

#include "render/medium_state.h"
#include "render/volume_path_tracer.h"

namespace ivory {

int RenderTileCount(int width, int height) {
  return ((width + kRenderTileSize - 1) / kRenderTileSize) *
         ((height + kRenderTileSize - 1) / kRenderTileSize);
}

int RenderChunkCount(int width, int height, int chunk_tiles) {
  const int tiles = RenderTileCount(width, height);
  if (chunk_tiles <= 0 || tiles <= chunk_tiles) return 1;
  return (tiles + chunk_tiles - 1) / chunk_tiles;
}

std::unique_ptr<Renderer> Renderer::Create(const Scene& scene, std::string* error) {
  if (scene.cameras.empty()) {
    *error = "the scene has no cameras: nothing to render";
    return nullptr;
  }
  if (scene.lights.empty()) {
    *error = "the scene has no lights: nothing to render";
    return nullptr;
  }
  const size_t geometries = 2 * scene.teeth.size() + scene.gums.size() + scene.diffuse.size();
  if (geometries > static_cast<size_t>(kMaxGeometries)) {
    *error = "the scene has " + std::to_string(geometries) + " meshes; the renderer supports " +
             std::to_string(kMaxGeometries);
    return nullptr;
  }
  return std::make_unique<VolumePathTracer>(scene);
}

}  // namespace ivory
