// Sample means with their standard errors, for the statistical gradient checks
// (tests/gradient_statistics_test.cc, bench/shape_gradient_check.cc).
#ifndef IVORY_TESTS_SAMPLE_STATISTICS_H_
#define IVORY_TESTS_SAMPLE_STATISTICS_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "model/rgb.h"

namespace ivory {
namespace testing {

struct MeanAndError {
  double mean = 0;
  double se = 0;  // standard error of the mean, from the sample variance
};

inline MeanAndError Summarize(const std::vector<double>& samples) {
  MeanAndError s;
  for (double v : samples) s.mean += v;
  s.mean /= samples.size();
  double ss = 0;
  for (double v : samples) ss += (v - s.mean) * (v - s.mean);
  s.se = std::sqrt(ss / (samples.size() - 1) / samples.size());
  return s;
}

// The mean over pixels and channels of a radiance image.
inline double ImageMean(const std::vector<Rgb>& image) {
  double sum = 0;
  for (const Rgb& c : image) sum += c.sum();
  return sum / (3.0 * image.size());
}

// Mean and standard error, entry by entry, of vectors sampled over independent seeds.
struct Spread {
  std::vector<double> mean, se;
};

// Per entry: mean and standard error over `renders` seeds (first_seed, first_seed + 1, ...) of
// `sample(seed)`, a vector of one length.
template <class SampleFn>
Spread Measure(int renders, uint64_t first_seed, SampleFn&& sample) {
  std::vector<std::vector<double>> samples;
  for (int k = 0; k < renders; ++k) samples.push_back(sample(first_seed + k));
  Spread s;
  const size_t n = samples[0].size();
  s.mean.assign(n, 0.0);
  s.se.assign(n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    for (const auto& x : samples) s.mean[i] += x[i] / renders;
    double ss = 0;
    for (const auto& x : samples) ss += (x[i] - s.mean[i]) * (x[i] - s.mean[i]);
    s.se[i] = std::sqrt(ss / (renders - 1) / renders);
  }
  return s;
}

// z-scores of the difference of two independent Spreads' means, over the entries with a spread.
struct Agreement {
  int entries = 0;
  double mean_z2 = 0, max_abs_z = 0;
};

inline Agreement Compare(const Spread& a, const Spread& b) {
  Agreement r;
  for (size_t i = 0; i < a.mean.size(); ++i) {
    const double se = std::hypot(a.se[i], b.se[i]);
    if (!(se > 0)) continue;
    const double z = (a.mean[i] - b.mean[i]) / se;
    r.mean_z2 += z * z;
    r.max_abs_z = std::max(r.max_abs_z, std::abs(z));
    ++r.entries;
  }
  if (r.entries > 0) r.mean_z2 /= r.entries;
  return r;
}

}  // namespace testing
}  // namespace ivory

#endif  // IVORY_TESTS_SAMPLE_STATISTICS_H_
