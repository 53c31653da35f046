// Counter-based random numbers: every number is a pure function of (seed, pass, pixel, sample,
// dimension), so an image does not depend on which thread traced which pixel, and a test can
// replay one path exactly (ARCHITECTURE.md §4 "Determinism").
//
// Given the pixel's sample count, the first kStratifiedDimensions numbers of each path are
// stratified across the pixel's samples (a padded (0,2)-sequence, as pbrt-v4's
// PaddedSobolSampler and Cycles' samplers): dimensions 2k and 2k+1 of the samples of one pixel
// are the points of a scrambled 2-D Sobol net, in an order permuted per pixel and pair. Each
// number is still exactly uniform (a random digital shift over 32 bits, random low bits) and
// pairs are independent of each other, so every estimator stays unbiased; what falls is the
// variance of the pixel mean — the pixel footprint (dimensions 0–1), the hero channel and the
// first flight (2–3), the first phase sample, and so on.
#ifndef IVORY_RENDER_PATH_SAMPLER_H_
#define IVORY_RENDER_PATH_SAMPLER_H_

#include <cstdint>

namespace ivory {

// Numbers of each path stratified across the pixel's samples (the rest are independent).
constexpr uint64_t kStratifiedDimensions = 16;

// Independent streams of one render, told apart by their pass.
enum class SamplingPass : uint64_t { kImage = 1, kGradient = 2, kBeauty = 3 };

// splitmix64's finaliser: a bijective 64-bit mixer with full avalanche.
inline uint64_t MixBits(uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// Reversal of the 32 bits of v.
inline uint32_t ReverseBits32(uint32_t v) {
  v = ((v >> 1) & 0x55555555u) | ((v & 0x55555555u) << 1);
  v = ((v >> 2) & 0x33333333u) | ((v & 0x33333333u) << 2);
  v = ((v >> 4) & 0x0f0f0f0fu) | ((v & 0x0f0f0f0fu) << 4);
  v = ((v >> 8) & 0x00ff00ffu) | ((v & 0x00ff00ffu) << 8);
  return (v >> 16) | (v << 16);
}

// Element i of a pseudo-random permutation of 0..n-1 chosen by `seed` (Kensler's hashed
// permutation: a bijective mix of the bits below n's power of two, cycle-walked into range).
inline uint32_t PermutationElement(uint32_t i, uint32_t n, uint32_t seed) {
  uint32_t w = n - 1;
  w |= w >> 1;
  w |= w >> 2;
  w |= w >> 4;
  w |= w >> 8;
  w |= w >> 16;
  do {
    i ^= seed;
    i *= 0xe170893du;
    i ^= seed >> 16;
    i ^= (i & w) >> 4;
    i ^= seed >> 8;
    i *= 0x0929eb3fu;
    i ^= seed >> 23;
    i ^= (i & w) >> 1;
    i *= 1u | seed >> 27;
    i *= 0x6935fa69u;
    i ^= (i & w) >> 11;
    i *= 0x74dcb303u;
    i ^= (i & w) >> 2;
    i *= 0x9e501cc3u;
    i ^= (i & w) >> 2;
    i *= 0xc860a3dfu;
    i &= w;
    i ^= i >> 5;
  } while (i >= n);
  return (i + seed) % n;
}

// Dimension `d` (0 or 1) of point i of the 2-D Sobol sequence, as 32 fractional bits: the
// van der Corput sequence and the second Sobol generator. Together a (0,2)-sequence.
inline uint32_t Sobol2D(uint32_t i, int d) {
  if (d == 0) return ReverseBits32(i);
  uint32_t x = 0;
  for (uint32_t v = 0x80000000u; i != 0; i >>= 1, v ^= v >> 1) {
    if (i & 1) x ^= v;
  }
  return x;
}

// A hashed nested uniform (Owen) scramble of 32 fractional bits (Laine and Karras; the
// constants of pbrt-v4's FastOwenScrambler): each bit is flipped as a function of the bits
// above it only, which keeps a net a net.
inline uint32_t OwenScramble(uint32_t v, uint32_t seed) {
  v = ReverseBits32(v);
  v ^= v * 0x3d20adeau;
  v += seed;
  v *= (seed >> 16) | 1u;
  v ^= v * 0x05526c56u;
  v ^= v * 0x53a22864u;
  return ReverseBits32(v);
}

class PathSampler {
 public:
  // Independent numbers for every dimension (no stratification).
  PathSampler(uint64_t seed, SamplingPass pass, uint64_t pixel, uint64_t sample)
      : PathSampler(seed, pass, pixel, sample, 0) {}
  // Sample `sample` of `samples_per_pixel` of the pixel: the first kStratifiedDimensions
  // numbers stratified across those samples (samples_per_pixel ≤ 1: none).
  PathSampler(uint64_t seed, SamplingPass pass, uint64_t pixel, uint64_t sample,
              uint64_t samples_per_pixel)
      : pixel_key_(MixBits(MixBits(MixBits(seed) ^ static_cast<uint64_t>(pass)) ^ pixel)),
        key_(MixBits(pixel_key_ ^ sample)),
        sample_(static_cast<uint32_t>(sample)),
        samples_per_pixel_(samples_per_pixel > 1 && samples_per_pixel <= 0xffffffffu
                               ? static_cast<uint32_t>(samples_per_pixel)
                               : 0) {}

  // Uniform in [0, 1), 53 bits: the mixed counter's, or, stratified, a scrambled net point's
  // 32 high bits over 21 independent ones.
  double Next() {
    const uint64_t d = dimension_++;
    const uint64_t bits = MixBits(key_ ^ MixBits(d));
    if (samples_per_pixel_ == 0 || d >= kStratifiedDimensions) {
      return static_cast<double>(bits >> 11) * 0x1.0p-53;
    }
    // Both numbers of a pair come from one net point: drawn at the even dimension.
    if ((d & 1) == 0) {
      const uint64_t pair = MixBits(pixel_key_ ^ MixBits((d >> 1) + 0x632be59bd9b4e019ull));
      const uint32_t index =
          PermutationElement(sample_, samples_per_pixel_, static_cast<uint32_t>(pair));
      const uint64_t owen = MixBits(pair);
      const uint64_t shift = MixBits(owen);
      // Owen scrambling keeps the net; the digital shifts (XORs with uniform bits of their
      // own) make each number exactly uniform over the 2^32 grid whatever the hash's quality.
      pair_first_ = OwenScramble(Sobol2D(index, 0), static_cast<uint32_t>(owen)) ^
                    static_cast<uint32_t>(shift);
      pair_second_ = OwenScramble(Sobol2D(index, 1), static_cast<uint32_t>(owen >> 32)) ^
                     static_cast<uint32_t>(shift >> 32);
    }
    const uint32_t x = (d & 1) == 0 ? pair_first_ : pair_second_;
    return static_cast<double>(x) * 0x1.0p-32 + static_cast<double>(bits >> 43) * 0x1.0p-53;
  }

  // An independent stream derived from this one's key, leaving this one's counter untouched:
  // a side estimate (the dentin interface term's virtual vertex) must not shift the numbers of
  // the path that spawned it. Never stratified.
  PathSampler Fork(uint64_t stream) const {
    return PathSampler(MixBits(key_ ^ MixBits(stream ^ 0x5bd1e9955bd1e995ull)));
  }

 private:
  explicit PathSampler(uint64_t key) : key_(key) {}

  uint64_t pixel_key_ = 0;
  uint64_t key_;
  uint32_t sample_ = 0;
  uint32_t samples_per_pixel_ = 0;  // 0: not stratified
  uint32_t pair_first_ = 0, pair_second_ = 0;  // the current pair's net point
  uint64_t dimension_ = 0;
};

}  // namespace ivory

#endif  // IVORY_RENDER_PATH_SAMPLER_H_
