#include "render/path_sampler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace ivory {
namespace {

// Every elementary interval [a/2^i, (a+1)/2^i) x [b/2^(m-i), (b+1)/2^(m-i)) holds exactly one of
// the 2^m points: the (0, m, 2)-net property that the stratification rests on.
bool IsZeroMTwoNet(const std::vector<double>& x, const std::vector<double>& y, int m) {
  const int n = 1 << m;
  if (static_cast<int>(x.size()) != n) return false;
  for (int i = 0; i <= m; ++i) {
    const int nx = 1 << i, ny = 1 << (m - i);
    std::vector<int> count(n, 0);
    for (int k = 0; k < n; ++k) {
      const int a = static_cast<int>(x[k] * nx), b = static_cast<int>(y[k] * ny);
      if (++count[a * ny + b] > 1) return false;
    }
  }
  return true;
}

TEST(PathSamplerTest, PermutationElementIsABijection) {
  for (uint32_t n : {1u, 2u, 3u, 5u, 16u, 17u, 64u, 100u, 255u, 256u, 1000u}) {
    for (uint32_t seed : {0u, 1u, 0xdeadbeefu, 0x12345678u}) {
      std::vector<int> seen(n, 0);
      for (uint32_t i = 0; i < n; ++i) {
        const uint32_t j = PermutationElement(i, n, seed);
        ASSERT_LT(j, n) << "n " << n << " seed " << seed;
        ++seen[j];
      }
      for (uint32_t j = 0; j < n; ++j) EXPECT_EQ(seen[j], 1) << "n " << n << " element " << j;
    }
  }
}

TEST(PathSamplerTest, SobolPointsFormNets) {
  for (int m = 1; m <= 10; ++m) {
    std::vector<double> x, y;
    for (uint32_t i = 0; i < (1u << m); ++i) {
      x.push_back(Sobol2D(i, 0) * 0x1.0p-32);
      y.push_back(Sobol2D(i, 1) * 0x1.0p-32);
    }
    EXPECT_TRUE(IsZeroMTwoNet(x, y, m)) << "m " << m;
  }
  // The second generator's first points: 1/2, 3/4 and 1/4 after 0.
  EXPECT_EQ(Sobol2D(1, 1), 0x80000000u);
  EXPECT_EQ(Sobol2D(2, 1), 0xc0000000u);
  EXPECT_EQ(Sobol2D(3, 1), 0x40000000u);
}

TEST(PathSamplerTest, OwenScrambleKeepsNets) {
  for (uint32_t seed : {1u, 77u, 0xcafef00du}) {
    std::vector<double> x, y;
    for (uint32_t i = 0; i < 256; ++i) {
      x.push_back(OwenScramble(Sobol2D(i, 0), seed) * 0x1.0p-32);
      y.push_back(OwenScramble(Sobol2D(i, 1), seed * 3 + 1) * 0x1.0p-32);
    }
    EXPECT_TRUE(IsZeroMTwoNet(x, y, 8)) << "seed " << seed;
  }
}

// The samples of one pixel: each stratified pair of dimensions is a net over the samples.
TEST(PathSamplerTest, PixelSamplesAreStratifiedPairByPair) {
  constexpr int kSpp = 64;
  for (uint64_t pixel : {0ull, 12345ull, 1ull << 40}) {
    std::vector<std::vector<double>> numbers(kSpp);
    for (int s = 0; s < kSpp; ++s) {
      PathSampler sampler(7, SamplingPass::kImage, pixel, s, kSpp);
      for (uint64_t d = 0; d < kStratifiedDimensions + 4; ++d) {
        const double u = sampler.Next();
        ASSERT_GE(u, 0.0);
        ASSERT_LT(u, 1.0);
        numbers[s].push_back(u);
      }
    }
    for (uint64_t d = 0; d < kStratifiedDimensions; d += 2) {
      std::vector<double> x, y;
      for (int s = 0; s < kSpp; ++s) {
        x.push_back(numbers[s][d]);
        y.push_back(numbers[s][d + 1]);
      }
      EXPECT_TRUE(IsZeroMTwoNet(x, y, 6)) << "pixel " << pixel << " dimensions " << d;
    }
    // Past the stratified dimensions: independent numbers, which a net would be only by a
    // chance of far less than 1e-6.
    std::vector<double> x, y;
    for (int s = 0; s < kSpp; ++s) {
      x.push_back(numbers[s][kStratifiedDimensions]);
      y.push_back(numbers[s][kStratifiedDimensions + 1]);
    }
    EXPECT_FALSE(IsZeroMTwoNet(x, y, 6));
  }
}

// Without a sample count, or with one sample, the numbers are the counter's, as before the
// stratification (every stored seed keeps its meaning for the tests that replay one path).
TEST(PathSamplerTest, UnstratifiedNumbersAreTheCounters) {
  const uint64_t key = MixBits(MixBits(MixBits(MixBits(5) ^ 2) ^ 99) ^ 3);
  PathSampler plain(5, SamplingPass::kGradient, 99, 3);
  PathSampler one(5, SamplingPass::kGradient, 99, 3, 1);
  for (uint64_t d = 0; d < 20; ++d) {
    const double expected = static_cast<double>(MixBits(key ^ MixBits(d)) >> 11) * 0x1.0p-53;
    EXPECT_EQ(plain.Next(), expected);
    EXPECT_EQ(one.Next(), expected);
  }
}

// Over pixels (independent scrambles), any one sample's numbers are uniform and the pairs
// independent: every estimator that uses them stays unbiased. Chi-square over a 4 x 4 grid of
// each pair (15 degrees of freedom; 40 is beyond the 0.9995 quantile), and the correlation of
// numbers of different pairs within a few standard errors of 0.
TEST(PathSamplerTest, EachSampleIsUniformOverPixels) {
  constexpr int kPixels = 20000, kSpp = 16;
  for (int sample : {0, 5, 15}) {
    std::vector<std::vector<double>> u(kPixels);
    for (int p = 0; p < kPixels; ++p) {
      PathSampler sampler(11, SamplingPass::kImage, p, sample, kSpp);
      for (uint64_t d = 0; d < kStratifiedDimensions; ++d) u[p].push_back(sampler.Next());
    }
    for (uint64_t d = 0; d < kStratifiedDimensions; d += 2) {
      std::vector<int> count(16, 0);
      for (int p = 0; p < kPixels; ++p) {
        ++count[static_cast<int>(4 * u[p][d]) * 4 + static_cast<int>(4 * u[p][d + 1])];
      }
      double chi2 = 0;
      const double expected = kPixels / 16.0;
      for (int c : count) chi2 += (c - expected) * (c - expected) / expected;
      EXPECT_LT(chi2, 40.0) << "sample " << sample << " dimensions " << d;
    }
    for (uint64_t d = 0; d + 2 < kStratifiedDimensions; d += 2) {
      double sxy = 0;
      for (int p = 0; p < kPixels; ++p) sxy += (u[p][d] - 0.5) * (u[p][d + 2] - 0.5);
      // Each term has variance 1/144; the sum's standard error is √(N/144).
      EXPECT_LT(std::abs(sxy) / std::sqrt(kPixels / 144.0), 4.5)
          << "sample " << sample << " dimensions " << d << ", " << d + 2;
    }
  }
}

// What the stratification is for: the variance of a pixel's mean of a smooth integrand over
// the first pair falls far below the independent estimator's (for a (0,2)-net with Owen
// scrambling, O(N^-3) against N^-1: measured 0.0009 of it at 64 samples). Over 2000 pixels.
TEST(PathSamplerTest, StratifiedPixelMeansHaveLowerVariance) {
  constexpr int kPixels = 2000, kSpp = 64;
  auto f = [](double x, double y) { return std::exp(-3 * (x - 0.3) * (x - 0.3)) * (1 + y * y); };
  double var[2];
  for (int stratified = 0; stratified < 2; ++stratified) {
    double sum = 0, sum2 = 0;
    for (int p = 0; p < kPixels; ++p) {
      double mean = 0;
      for (int s = 0; s < kSpp; ++s) {
        PathSampler sampler(3, SamplingPass::kImage, p, s, stratified ? kSpp : 0);
        const double x = sampler.Next(), y = sampler.Next();
        mean += f(x, y) / kSpp;
      }
      sum += mean;
      sum2 += mean * mean;
    }
    var[stratified] = sum2 / kPixels - (sum / kPixels) * (sum / kPixels);
  }
  EXPECT_LT(var[1], 0.01 * var[0]) << "independent " << var[0] << ", stratified " << var[1];
}

}  // namespace
}  // namespace ivory
