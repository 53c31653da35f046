#include "model/henyey_greenstein.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "model/constants.h"

namespace ivory {
namespace {

constexpr double kTwoPi = 2.0 * kPi;
// chi-square critical value for 19 degrees of freedom at p = 1e-4 (upper tail).
constexpr double kChi2Critical19 = 50.80;
constexpr int kBins = 20;

// Uniform in [0, 1) from the top 53 bits, so the stream is the same on every standard library.
class Uniform {
 public:
  explicit Uniform(uint64_t seed) : rng_(seed) {}
  double operator()() { return (rng_() >> 11) * 0x1.0p-53; }

 private:
  std::mt19937_64 rng_;
};

// Composite Simpson's rule on [a, b] with n (even) intervals.
double Simpson(const std::function<double(double)>& f, double a, double b, int n) {
  const double h = (b - a) / n;
  double sum = f(a) + f(b);
  for (int i = 1; i < n; ++i) sum += (i % 2 ? 4.0 : 2.0) * f(a + i * h);
  return sum * h / 3.0;
}

// Probability of each of kBins equal bins of mu in [-1, 1] under the mu-density `density`.
std::vector<double> BinProbabilities(const std::function<double(double)>& density) {
  std::vector<double> p(kBins);
  for (int k = 0; k < kBins; ++k) {
    p[k] = Simpson(density, -1.0 + 2.0 * k / kBins, -1.0 + 2.0 * (k + 1) / kBins, 2000);
  }
  return p;
}

double ChiSquare(const std::vector<int>& counts, const std::vector<double>& probabilities, int n) {
  double chi2 = 0.0;
  for (int k = 0; k < kBins; ++k) {
    const double expected = n * probabilities[k];
    chi2 += (counts[k] - expected) * (counts[k] - expected) / expected;
  }
  return chi2;
}

int BinOf(double mu) { return std::min(kBins - 1, static_cast<int>((mu + 1.0) * 0.5 * kBins)); }

const std::vector<double>& TestGs() {
  static const std::vector<double> gs = {-0.95, -0.6, -0.3, -1e-4, 0.0, 1e-5,
                                         5e-4,  0.2,  0.5,  0.8,   0.9, 0.95};
  return gs;
}

TwoLobePhase TestPhase() {
  TwoLobePhase p;
  p.beta = Rgb(0.9, 0.6, 0.3);
  p.g1 = Rgb(0.85, 0.7, 0.95);
  p.g2 = Rgb(-0.3, 0.1, -0.6);
  return p;
}

TEST(HenyeyGreensteinTest, KnownValues) {
  EXPECT_NEAR(HenyeyGreenstein(0.3, 0.0), kInvFourPi, 1e-15);
  // g = 0.5, mu = 1: (1 - 0.25) / (4 pi 0.5^3) = 6 / (4 pi).
  EXPECT_NEAR(HenyeyGreenstein(1.0, 0.5), 6.0 * kInvFourPi, 1e-13);
  // g = 0.5, mu = -1: 0.75 / (4 pi 1.5^3).
  EXPECT_NEAR(HenyeyGreenstein(-1.0, 0.5), 0.75 / 3.375 * kInvFourPi, 1e-13);
  // Forward scattering dominates for g > 0, backward for g < 0.
  EXPECT_GT(HenyeyGreenstein(0.9, 0.6), HenyeyGreenstein(-0.9, 0.6));
  EXPECT_LT(HenyeyGreenstein(0.9, -0.6), HenyeyGreenstein(-0.9, -0.6));
}

TEST(HenyeyGreensteinTest, IntegratesToOneWithMeanCosineG) {
  for (double g : TestGs()) {
    const double norm =
        Simpson([g](double mu) { return kTwoPi * HenyeyGreenstein(mu, g); }, -1, 1, 200000);
    const double mean =
        Simpson([g](double mu) { return kTwoPi * mu * HenyeyGreenstein(mu, g); }, -1, 1, 200000);
    EXPECT_NEAR(norm, 1.0, 1e-8) << "g = " << g;
    EXPECT_NEAR(mean, g, 1e-8) << "g = " << g;
  }
}

TEST(HenyeyGreensteinTest, TwoLobeIntegratesToOnePerChannel) {
  const TwoLobePhase p = TestPhase();
  for (int c = 0; c < 3; ++c) {
    const double norm =
        Simpson([&](double mu) { return kTwoPi * EvalTwoLobe(p, mu)[c]; }, -1, 1, 200000);
    const double mean =
        Simpson([&](double mu) { return kTwoPi * mu * EvalTwoLobe(p, mu)[c]; }, -1, 1, 200000);
    EXPECT_NEAR(norm, 1.0, 1e-8) << "channel " << c;
    EXPECT_NEAR(mean, TwoLobeMeanCosine(p)[c], 1e-8) << "channel " << c;
  }
}

TEST(HenyeyGreensteinTest, SampleEndpointsAndMonotone) {
  for (double g : TestGs()) {
    EXPECT_NEAR(SampleHenyeyGreensteinMu(g, 0.0), -1.0, 1e-14) << g;
    EXPECT_NEAR(SampleHenyeyGreensteinMu(g, 1.0), 1.0, 1e-14) << g;
    double previous = -1.0;
    for (int i = 1; i <= 1000; ++i) {
      const double mu = SampleHenyeyGreensteinMu(g, i / 1000.0);
      EXPECT_GE(mu, previous) << g;
      previous = mu;
    }
  }
  // Isotropic limit: mu = 2u - 1 exactly.
  EXPECT_DOUBLE_EQ(SampleHenyeyGreensteinMu(0.0, 0.3), -0.4);
}

// The sampled mu must be the inverse of the CDF
// P(mu) = (1 - g^2) / (2g) (1 / sqrt(1 + g^2 - 2 g mu) - 1 / (1 + g)), also for tiny g, where
// the textbook inverse loses digits. (For tiny g the closed form itself cancels, so there the CDF
// is integrated numerically; the density is then nearly linear and Simpson's rule is exact to
// round-off.)
double HgCdf(double g, double mu) {
  if (std::abs(g) < 1e-2) {
    return Simpson([g](double m) { return kTwoPi * HenyeyGreenstein(m, g); }, -1.0, mu, 2000);
  }
  return (1.0 - g * g) / (2.0 * g) *
         (1.0 / std::sqrt(1.0 + g * g - 2.0 * g * mu) - 1.0 / (1.0 + g));
}

TEST(HenyeyGreensteinTest, SampleInvertsCdf) {
  for (double g : {-0.95, -0.3, -1e-7, 1e-6, 1e-3, 0.4, 0.95, 0.99}) {
    for (double u : {0.01, 0.2, 0.5, 0.77, 0.99}) {
      const double mu = SampleHenyeyGreensteinMu(g, u);
      EXPECT_NEAR(HgCdf(g, mu), u, 1e-12) << "g = " << g << " u = " << u;
    }
  }
}

TEST(HenyeyGreensteinTest, SampleHistogramMatchesDensity) {
  constexpr int kN = 200000;
  for (double g : TestGs()) {
    Uniform uniform(1234);
    std::vector<int> counts(kBins, 0);
    double sum = 0.0, sum2 = 0.0;
    for (int i = 0; i < kN; ++i) {
      const double mu = SampleHenyeyGreensteinMu(g, uniform());
      ASSERT_GE(mu, -1.0);
      ASSERT_LE(mu, 1.0);
      ++counts[BinOf(mu)];
      sum += mu;
      sum2 += mu * mu;
    }
    const auto probabilities =
        BinProbabilities([g](double mu) { return kTwoPi * HenyeyGreenstein(mu, g); });
    EXPECT_LT(ChiSquare(counts, probabilities, kN), kChi2Critical19) << "g = " << g;
    const double mean = sum / kN;
    const double se = std::sqrt((sum2 / kN - mean * mean) / (kN - 1));
    EXPECT_NEAR(mean, g, 5.0 * se) << "g = " << g;
  }
}

TEST(HenyeyGreensteinTest, SampleTwoLobePdfAndDirection) {
  const TwoLobePhase p = TestPhase();
  const Eigen::Vector3d incoming = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  Uniform uniform(99);
  for (int i = 0; i < 1000; ++i) {
    const PhaseSample s = SampleTwoLobe(p, incoming, uniform(), uniform(), uniform(), uniform());
    const Rgb value = EvalTwoLobe(p, s.mu);
    EXPECT_LT((s.value - value).abs().maxCoeff(), 1e-15 * value.maxCoeff());
    EXPECT_NEAR(s.pdf, (value[0] + value[1] + value[2]) / 3.0, 1e-14 * s.pdf);
    EXPECT_NEAR(s.direction.norm(), 1.0, 1e-12);
    EXPECT_NEAR(s.direction.dot(incoming), s.mu, 1e-12);
  }
}

TEST(HenyeyGreensteinTest, SampleTwoLobeDegenerateBeta) {
  // beta = 1 must always pick lobe 1 and beta = 0 lobe 2, even at u_lobe = 0 or -> 1.
  TwoLobePhase p;
  p.beta = Rgb(1.0, 0.0, 1.0);
  p.g1 = Rgb::Constant(0.9);
  p.g2 = Rgb::Constant(-0.9);
  const Eigen::Vector3d z(0, 0, 1);
  for (double u_lobe : {0.0, 0.5, 1.0 - 1e-16}) {
    EXPECT_DOUBLE_EQ(SampleTwoLobe(p, z, 0.1, u_lobe, 0.5, 0.0).mu,
                     SampleHenyeyGreensteinMu(0.9, 0.5));
    EXPECT_DOUBLE_EQ(SampleTwoLobe(p, z, 0.5, u_lobe, 0.5, 0.0).mu,
                     SampleHenyeyGreensteinMu(-0.9, 0.5));
  }
  // u_channel = 1 (outside [0, 1)) still selects a valid channel.
  EXPECT_TRUE(std::isfinite(SampleTwoLobe(p, z, 1.0, 0.5, 0.5, 0.0).pdf));
}

// The distribution of mu is the mixture (1/3) sum_c fp_c; value_c / pdf is an unbiased weight
// for the integral of fp_c over the sphere (= 1); the mean direction is the mixture's mean
// cosine times `incoming` (no azimuthal bias).
TEST(HenyeyGreensteinTest, SampleTwoLobeStatistics) {
  constexpr int kN = 200000;
  const TwoLobePhase p = TestPhase();
  const Eigen::Vector3d incoming = Eigen::Vector3d(-0.2, 0.9, 0.4).normalized();
  Uniform uniform(2024);
  std::vector<int> counts(kBins, 0);
  Rgb w_sum = Rgb::Zero(), w_sum2 = Rgb::Zero();
  Eigen::Vector3d d_sum = Eigen::Vector3d::Zero();
  Eigen::Array3d d_sum2 = Eigen::Array3d::Zero();
  for (int i = 0; i < kN; ++i) {
    const PhaseSample s = SampleTwoLobe(p, incoming, uniform(), uniform(), uniform(), uniform());
    ++counts[BinOf(s.mu)];
    const Rgb w = s.value / s.pdf;
    w_sum += w;
    w_sum2 += w * w;
    d_sum += s.direction;
    d_sum2 += s.direction.array().square();
  }
  const auto probabilities =
      BinProbabilities([&p](double mu) { return kTwoPi * EvalTwoLobe(p, mu).mean(); });
  EXPECT_LT(ChiSquare(counts, probabilities, kN), kChi2Critical19);
  for (int c = 0; c < 3; ++c) {
    const double mean = w_sum[c] / kN;
    const double se = std::sqrt((w_sum2[c] / kN - mean * mean) / (kN - 1));
    EXPECT_GT(se, 0.0);
    EXPECT_NEAR(mean, 1.0, 5.0 * se) << "channel " << c;
  }
  const Eigen::Vector3d expected_direction = TwoLobeMeanCosine(p).mean() * incoming;
  for (int k = 0; k < 3; ++k) {
    const double mean = d_sum[k] / kN;
    const double se = std::sqrt((d_sum2[k] / kN - mean * mean) / (kN - 1));
    EXPECT_NEAR(mean, expected_direction[k], 5.0 * se) << "component " << k;
  }
}

TEST(HenyeyGreensteinTest, DerivativeOfHgMatchesCentralDifference) {
  for (double g : {-0.9, -0.2, 0.0, 0.3, 0.9}) {
    for (double mu : {-1.0, -0.4, 0.2, 0.95, 1.0}) {
      const double h = 1e-6;
      const double fd = (HenyeyGreenstein(mu, g + h) - HenyeyGreenstein(mu, g - h)) / (2.0 * h);
      EXPECT_NEAR(HenyeyGreensteinDg(mu, g), fd, 1e-6 * (1.0 + std::abs(fd))) << g << " " << mu;
    }
  }
}

TEST(HenyeyGreensteinTest, LogGradientMatchesCentralDifferences) {
  const TwoLobePhase p = TestPhase();
  const double h = 1e-6;
  // Explicit return type: returning the .log() expression would dangle on the temporary.
  auto log_f = [](const TwoLobePhase& q, double mu) -> Rgb { return EvalTwoLobe(q, mu).log(); };
  for (double mu : {-1.0, -0.6, 0.0, 0.5, 0.9, 1.0}) {
    const TwoLobeLogDerivatives d = TwoLobeLogGradient(p, mu);
    const Rgb* analytic[3] = {&d.d_beta, &d.d_g1, &d.d_g2};
    for (int which = 0; which < 3; ++which) {
      TwoLobePhase plus = p, minus = p;
      Rgb& up = which == 0 ? plus.beta : which == 1 ? plus.g1 : plus.g2;
      Rgb& down = which == 0 ? minus.beta : which == 1 ? minus.g1 : minus.g2;
      up += h;
      down -= h;
      const Rgb fd = (log_f(plus, mu) - log_f(minus, mu)) / (2.0 * h);
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR((*analytic[which])[c], fd[c], 1e-6 * (1.0 + std::abs(fd[c])))
            << "parameter " << which << " channel " << c << " mu " << mu;
      }
    }
  }
}

}  // namespace
}  // namespace ivory
