// Sample means with their standard errors, for the statistical gradient checks
// (tests/gradient_statistics_test.cc, bench/shape_gradient_check.cc).
#ifndef IVORY_TESTS_SAMPLE_STATISTICS_H_
#define IVORY_TESTS_SAMPLE_STATISTICS_H_

#include <cmath>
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

}  // namespace testing
}  // namespace ivory

#endif  // IVORY_TESTS_SAMPLE_STATISTICS_H_
