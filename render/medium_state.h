// Which closed surfaces a path is inside, and the medium that follows from the priority rule
// dentin > enamel > gums > air (ARCHITECTURE.md §3 "Regions").
#ifndef IVORY_RENDER_MEDIUM_STATE_H_
#define IVORY_RENDER_MEDIUM_STATE_H_

#include <cstdint>

#include "data/scene.h"
#include "render/embree_scene.h"

namespace ivory {

// Up to kMaxGeometries geometries; the scene format's 14-tooth jaw uses about 31.
constexpr int kMaxGeometries = kMaxSceneMeshes;  // the scene loader enforces it

enum class RegionKind : int { kAir, kEnamel, kDentin, kGums };

struct Region {
  RegionKind kind = RegionKind::kAir;
  int object = -1;  // tooth or gums index
  bool operator==(const Region& o) const { return kind == o.kind && object == o.object; }
  bool operator!=(const Region& o) const { return !(*this == o); }
};

class MediumState {
 public:
  void Set(int geometry, bool inside) {
    const uint64_t bit = uint64_t{1} << (geometry & 63);
    if (inside) {
      bits_[geometry >> 6] |= bit;
    } else {
      bits_[geometry >> 6] &= ~bit;
    }
  }
  bool Inside(int geometry) const { return (bits_[geometry >> 6] >> (geometry & 63)) & 1u; }
  uint64_t word(int i) const { return bits_[i]; }

 private:
  uint64_t bits_[kMaxGeometries / 64] = {0, 0};
};

// Geometry masks of each surface kind, precomputed once per scene.
class RegionResolver {
 public:
  explicit RegionResolver(const EmbreeScene& scene) : scene_(&scene) {
    for (int g = 0; g < scene.num_geometries(); ++g) {
      uint64_t* mask = nullptr;
      switch (scene.info(g).kind) {
        case SurfaceKind::kDentin: mask = dentin_; break;
        case SurfaceKind::kEnamel: mask = enamel_; break;
        case SurfaceKind::kGums: mask = gums_; break;
        case SurfaceKind::kDiffuse: break;
      }
      if (mask) mask[g >> 6] |= uint64_t{1} << (g & 63);
    }
  }

  Region Resolve(const MediumState& state) const {
    int g = First(state, dentin_);
    if (g >= 0) return {RegionKind::kDentin, scene_->info(g).object};
    g = First(state, enamel_);
    if (g >= 0) return {RegionKind::kEnamel, scene_->info(g).object};
    g = First(state, gums_);
    if (g >= 0) return {RegionKind::kGums, scene_->info(g).object};
    return {};
  }

 private:
  static int First(const MediumState& state, const uint64_t* mask) {
    for (int i = 0; i < kMaxGeometries / 64; ++i) {
      const uint64_t m = state.word(i) & mask[i];
      if (m) return 64 * i + __builtin_ctzll(m);
    }
    return -1;
  }

  const EmbreeScene* scene_;
  uint64_t dentin_[kMaxGeometries / 64] = {0, 0};
  uint64_t enamel_[kMaxGeometries / 64] = {0, 0};
  uint64_t gums_[kMaxGeometries / 64] = {0, 0};
};

}  // namespace ivory

#endif  // IVORY_RENDER_MEDIUM_STATE_H_
