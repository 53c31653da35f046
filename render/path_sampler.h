// Counter-based random numbers: every number is a pure function of (seed, pass, pixel, sample,
// dimension), so an image does not depend on which thread traced which pixel, and a test can
// replay one path exactly (ARCHITECTURE.md §4 "Determinism").
#ifndef IVORY_RENDER_PATH_SAMPLER_H_
#define IVORY_RENDER_PATH_SAMPLER_H_

#include <cstdint>

namespace ivory {

// Independent streams of one render, told apart by their pass.
enum class SamplingPass : uint64_t { kImage = 1, kGradient = 2, kBeauty = 3 };

// splitmix64's finaliser: a bijective 64-bit mixer with full avalanche.
inline uint64_t MixBits(uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

class PathSampler {
 public:
  PathSampler(uint64_t seed, SamplingPass pass, uint64_t pixel, uint64_t sample)
      : key_(MixBits(MixBits(MixBits(MixBits(seed) ^ static_cast<uint64_t>(pass)) ^ pixel) ^
                     sample)) {}

  // Uniform in [0, 1): the 53 high bits of the mixed counter.
  double Next() {
    const uint64_t bits = MixBits(key_ ^ MixBits(dimension_++));
    return static_cast<double>(bits >> 11) * 0x1.0p-53;
  }

  uint64_t dimension() const { return dimension_; }

  // An independent stream derived from this one's key, leaving this one's counter untouched:
  // a side estimate (the dentin interface term's virtual vertex) must not shift the numbers of
  // the path that spawned it.
  PathSampler Fork(uint64_t stream) const {
    return PathSampler(MixBits(key_ ^ MixBits(stream ^ 0x5bd1e9955bd1e995ull)));
  }

 private:
  explicit PathSampler(uint64_t key) : key_(key) {}

  uint64_t key_;
  uint64_t dimension_ = 0;
};

}  // namespace ivory

#endif  // IVORY_RENDER_PATH_SAMPLER_H_
