// Adam and Ceres' line search on analytic functions, through a cost function of the same shape
// as PhotoCostFunction: one residual r = sqrt(f(x)) with Jacobian ∇f / (2 r).
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "render/path_sampler.h"
#include "solver/adam_minimizer.h"
#include "solver/divergence_monitor.h"
#include "solver/gauss_newton_minimizer.h"

namespace ivory {
namespace {

// f(x) = Σ_i w_i (x_i − a_i)² + c (x_0 − a_0)² (x_1 − a_1)², minimum f = 0 at a (c couples the
// first two variables, so the problem is not separable); two parameter blocks.
class SqrtAnalyticCost : public ceres::DynamicCostFunction {
 public:
  SqrtAnalyticCost(std::vector<double> a, std::vector<double> w, double c, int first_block)
      : a_(std::move(a)), w_(std::move(w)), c_(c), first_block_(first_block) {
    AddParameterBlock(first_block_);
    AddParameterBlock(static_cast<int>(a_.size()) - first_block_);
    SetNumResiduals(1);
  }
  bool Evaluate(double const* const* p, double* r, double** j) const override {
    const int n = static_cast<int>(a_.size());
    std::vector<double> x(n), d(n), g(n);
    for (int i = 0; i < n; ++i) x[i] = i < first_block_ ? p[0][i] : p[1][i - first_block_];
    double f = 0;
    for (int i = 0; i < n; ++i) {
      d[i] = x[i] - a_[i];
      f += w_[i] * d[i] * d[i];
      g[i] = 2 * w_[i] * d[i];
    }
    f += c_ * d[0] * d[0] * d[1] * d[1];
    g[0] += 2 * c_ * d[0] * d[1] * d[1];
    g[1] += 2 * c_ * d[1] * d[0] * d[0];
    r[0] = std::sqrt(f);
    if (j) {
      for (int i = 0; i < n; ++i) {
        const double v = r[0] > 0 ? g[i] / (2 * r[0]) : 0.0;
        double* block = i < first_block_ ? j[0] : j[1];
        if (block) block[i < first_block_ ? i : i - first_block_] = v;
      }
    }
    return true;
  }

 private:
  std::vector<double> a_, w_;
  double c_;
  int first_block_;
};

struct AnalyticProblem {
  std::vector<double> a = {0.5, -1.0, 2.0, 0.25};
  std::vector<double> x = {3.0, 1.0, -1.0, 1.5};
  ceres::Problem problem;
  std::vector<ceres::ResidualBlockId> residuals;
  AnalyticProblem() {
    residuals.push_back(problem.AddResidualBlock(
        new SqrtAnalyticCost(a, {1.0, 2.0, 0.5, 4.0}, 0.3, 2), nullptr, x.data(), x.data() + 2));
    // A second residual block, so that minibatches have something to choose from.
    residuals.push_back(problem.AddResidualBlock(
        new SqrtAnalyticCost(a, {0.5, 0.5, 1.0, 1.0}, 0.0, 2), nullptr, x.data(), x.data() + 2));
  }
  double MaxError() const {
    double e = 0;
    for (size_t i = 0; i < a.size(); ++i) e = std::max(e, std::abs(x[i] - a[i]));
    return e;
  }
};

TEST(AdamMinimizerTest, ConvergesOnAnAnalyticFunction) {
  AnalyticProblem p;
  AdamOptions options;
  options.max_iterations = 3000;
  options.learning_rate = 0.05;
  options.decay = 0.999;
  AdamMinimizer adam(&p.problem, {p.x.data(), p.x.data() + 2}, p.residuals, options);
  double first_cost = -1, last_cost = -1;
  adam.after_step = [&](const AdamIteration& it, const AdamState&) {
    if (first_cost < 0) first_cost = it.cost;
    last_cost = it.cost;
    return true;
  };
  AdamState state;
  adam.Minimize(&state);
  EXPECT_EQ(state.iteration, 3000);
  EXPECT_LT(p.MaxError(), 1e-3);
  EXPECT_LT(last_cost, 1e-6 * first_cost);
}

TEST(AdamMinimizerTest, ResumingFromAStateContinuesBitForBit) {
  AdamOptions options;
  options.max_iterations = 200;
  options.minibatch = 1;
  AnalyticProblem straight;
  AdamMinimizer a(&straight.problem, {straight.x.data(), straight.x.data() + 2}, straight.residuals,
                  options);
  AdamState sa;
  a.Minimize(&sa);

  // Interrupted inside the averaged tail (steps 100..199), as a kill after a checkpoint.
  AnalyticProblem split;
  AdamMinimizer b(&split.problem, {split.x.data(), split.x.data() + 2}, split.residuals, options);
  b.after_step = [](const AdamIteration& it, const AdamState&) { return it.iteration < 136; };
  AdamState sb;
  b.Minimize(&sb);
  ASSERT_EQ(sb.iteration, 137);
  ASSERT_EQ(sb.averaged, 37);
  // "Resume": a new minimizer on a copy of the stored values and state.
  AnalyticProblem resumed;
  resumed.x = split.x;
  AdamMinimizer c(&resumed.problem, {resumed.x.data(), resumed.x.data() + 2}, resumed.residuals,
                  options);
  AdamState sc = sb;
  c.Minimize(&sc);
  EXPECT_EQ(sc.iteration, 200);
  EXPECT_EQ(resumed.x, straight.x);
  EXPECT_EQ(sc.m, sa.m);
  EXPECT_EQ(sc.v, sa.v);
  EXPECT_EQ(sc.average, sa.average);
}

TEST(AdamMinimizerTest, ReturnsTheMeanOfTheTailIterates) {
  AnalyticProblem p;
  AdamOptions options;
  options.max_iterations = 40;
  options.average_tail = 0.25;  // steps 30..39
  options.minibatch = 1;        // a stochastic gradient: the iterates keep moving
  AdamMinimizer adam(&p.problem, {p.x.data(), p.x.data() + 2}, p.residuals, options);
  EXPECT_EQ(adam.FirstAveragedStep(), 30);
  std::vector<double> sum(p.x.size(), 0.0), last;
  adam.after_step = [&](const AdamIteration& it, const AdamState&) {
    if (it.iteration >= 30) {
      for (size_t i = 0; i < sum.size(); ++i) sum[i] += p.x[i];
    }
    last.assign(p.x.begin(), p.x.end());
    return true;
  };
  AdamState state;
  adam.Minimize(&state);
  EXPECT_EQ(state.averaged, 10);
  for (size_t i = 0; i < sum.size(); ++i) EXPECT_NEAR(p.x[i], sum[i] / 10, 1e-12);
  EXPECT_NE(std::vector<double>(p.x.begin(), p.x.end()), last);

  // Off: the last iterate is returned.
  AnalyticProblem q;
  options.average_tail = 0;
  AdamMinimizer plain(&q.problem, {q.x.data(), q.x.data() + 2}, q.residuals, options);
  plain.after_step = [&](const AdamIteration&, const AdamState&) {
    last.assign(q.x.begin(), q.x.end());
    return true;
  };
  AdamState s2;
  plain.Minimize(&s2);
  EXPECT_EQ(s2.averaged, 0);
  EXPECT_EQ(std::vector<double>(q.x.begin(), q.x.end()), last);
}

TEST(AdamMinimizerTest, ApplyAverageAfterAnEarlyStopGivesTheTailSoFar) {
  AnalyticProblem p;
  AdamOptions options;
  options.max_iterations = 40;
  options.average_tail = 0.25;  // steps 30..39
  options.minibatch = 1;
  AdamMinimizer adam(&p.problem, {p.x.data(), p.x.data() + 2}, p.residuals, options);
  std::vector<double> sum(p.x.size(), 0.0);
  adam.after_step = [&](const AdamIteration& it, const AdamState&) {
    if (it.iteration >= 30) {
      for (size_t i = 0; i < sum.size(); ++i) sum[i] += p.x[i];
    }
    return it.iteration < 35;  // a budget ends the run after 6 averaged steps
  };
  AdamState state;
  adam.Minimize(&state);
  ASSERT_EQ(state.averaged, 6);
  adam.ApplyAverage(state);
  for (size_t i = 0; i < sum.size(); ++i) EXPECT_NEAR(p.x[i], sum[i] / 6, 1e-12);
}

TEST(AdamMinimizerTest, StopsWhenTheHookSaysSoAndSkipsNonFiniteSteps) {
  AnalyticProblem p;
  AdamOptions options;
  options.max_iterations = 100;
  AdamMinimizer adam(&p.problem, {p.x.data(), p.x.data() + 2}, p.residuals, options);
  adam.after_step = [](const AdamIteration& it, const AdamState&) { return it.iteration < 9; };
  AdamState state;
  adam.Minimize(&state);
  EXPECT_EQ(state.iteration, 10);

  // A NaN start: every evaluation is non-finite; no step may write NaN into the parameters.
  AnalyticProblem q;
  q.x[3] = std::nan("");
  const std::vector<double> before = q.x;
  AdamMinimizer nan_adam(&q.problem, {q.x.data(), q.x.data() + 2}, q.residuals, options);
  int skipped = 0;
  nan_adam.after_step = [&](const AdamIteration& it, const AdamState&) {
    skipped += it.skipped;
    return true;
  };
  AdamState nan_state;
  nan_adam.Minimize(&nan_state);
  EXPECT_EQ(skipped, 100);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(q.x[i], before[i]);
}

// ---- Gauss–Newton.

// r = sqrt(Σ_i w_i (x_i − a_i − e_i)²): a quadratic whose target moves by *e, the stand-in for
// the photos' and renders' Monte Carlo noise (an independent draw per iteration).
class NoisyQuadraticCost : public ceres::DynamicCostFunction {
 public:
  NoisyQuadraticCost(std::vector<double> a, std::vector<double> w, const std::vector<double>* e)
      : a_(std::move(a)), w_(std::move(w)), e_(e) {
    AddParameterBlock(static_cast<int>(a_.size()));
    SetNumResiduals(1);
  }
  bool Evaluate(double const* const* p, double* r, double** j) const override {
    double f = 0;
    std::vector<double> g(a_.size());
    for (size_t i = 0; i < a_.size(); ++i) {
      const double d = p[0][i] - a_[i] - (*e_)[i];
      f += w_[i] * d * d;
      g[i] = 2 * w_[i] * d;
    }
    r[0] = std::sqrt(f);
    if (j && j[0]) {
      for (size_t i = 0; i < a_.size(); ++i) j[0][i] = r[0] > 0 ? g[i] / (2 * r[0]) : 0.0;
    }
    return true;
  }

 private:
  std::vector<double> a_, w_;
  const std::vector<double>* e_;
};

// Gaussian draws keyed by (seed, t, i): resumed runs draw the same noise.
double Normal(uint64_t seed, int t, int i) {
  const uint64_t k = MixBits(seed ^ MixBits(uint64_t(t) * 131 + uint64_t(i) + 1));
  const double u1 = (double(MixBits(k) >> 11) + 0.5) * 0x1.0p-53;
  const double u2 = (double(MixBits(k + 1) >> 11) + 0.5) * 0x1.0p-53;
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
}

// Cost ½ r² = ½ Σ w_i (x_i − a_i − e_i)²: H = diag(w), the minimum x = a + e.
struct NoisyQuadratic {
  std::vector<double> a = {0.5, -1.0, 2.0}, w = {1.0, 4.0, 0.25};
  std::vector<double> x = {1.5, 0.0, 1.0}, e = {0, 0, 0};
  ceres::Problem problem;
  std::vector<ceres::ResidualBlockId> residuals;
  NoisyQuadratic() {
    residuals.push_back(
        problem.AddResidualBlock(new NoisyQuadraticCost(a, w, &e), nullptr, x.data()));
  }
  Eigen::MatrixXd Hessian() const { return Eigen::Vector3d(w[0], w[1], w[2]).asDiagonal(); }
  double NoiseFreeLoss() const {  // Σ w (x − a)²
    double sum = 0;
    for (int i = 0; i < 3; ++i) sum += w[i] * (x[i] - a[i]) * (x[i] - a[i]);
    return sum;
  }
};

TEST(GaussNewtonMinimizerTest, ConvergesOnACoupledAnalyticFunction) {
  AnalyticProblem p;
  GaussNewtonOptions options;
  options.max_iterations = 200;
  options.average_tail = 0;
  options.reestimate_distance = 0;  // one fixed, mismatched H (re-estimation: its own test)
  GaussNewtonMinimizer gn(&p.problem, {p.x.data(), p.x.data() + 2}, p.residuals,
                          std::vector<bool>(4, true), options);
  int hessians = 0;
  // H of the quadratic part at the minimum (the coupling term vanishes there): the fixed H is
  // not the Hessian along the way, so this also tests that a mismatched H still converges.
  gn.compute_information = [&] {
    ++hessians;
    return Eigen::Vector4d(1.5, 2.5, 1.5, 5.0).asDiagonal().toDenseMatrix();
  };
  bool clamped = false;
  gn.after_step = [&](const GaussNewtonIteration& it, const GaussNewtonState&) {
    clamped = clamped || it.clamped;
    EXPECT_LE(it.step_norm, options.max_step + 1e-15);
    return true;
  };
  GaussNewtonState state;
  gn.Minimize(&state);
  EXPECT_EQ(hessians, 1);
  EXPECT_EQ(state.iteration, 200);
  EXPECT_TRUE(clamped) << "the first steps (distance ~2.5) exceed max_step";
  EXPECT_LT(p.MaxError(), 1e-8);
}

TEST(GaussNewtonMinimizerTest, TailAverageHasTheVarianceOfTheNoiseOverTheTailLength) {
  // With the exact H, x_{t+1} = (1 − η) x_t + η (a + e_t): the iterates are AR(1) around a with
  // variance η/(2 − η) σ², and the mean of N tail iterates has variance ≈ σ²/N whatever η.
  const double sigma = 0.05;
  const int kRuns = 400;
  GaussNewtonOptions options;
  options.max_iterations = 80;  // tail: the last 40
  options.step_fraction = 0.5;
  options.max_step = 10;
  double sum[3] = {0, 0, 0}, sum2[3] = {0, 0, 0};
  for (int run = 0; run < kRuns; ++run) {
    NoisyQuadratic q;
    GaussNewtonMinimizer gn(&q.problem, {q.x.data()}, q.residuals, {true, true, true}, options);
    gn.compute_information = [&] { return q.Hessian(); };
    gn.before_evaluation = [&](int t) {
      for (int i = 0; i < 3; ++i) q.e[i] = sigma * Normal(run, t, i);
    };
    GaussNewtonState state;
    gn.Minimize(&state);
    ASSERT_EQ(state.averaged, 40);
    for (int i = 0; i < 3; ++i) {
      const double d = q.x[i] - q.a[i];
      sum[i] += d;
      sum2[i] += d * d;
    }
  }
  // The AR(1) mean's exact variance for N = 40, φ = 1 − η, started at stationarity, is within
  // 5 % of σ²/N; the start's transient (φ^40 ≈ 1e-12) is gone.
  const double predicted = sigma * sigma / 40;
  for (int i = 0; i < 3; ++i) {
    const double mean = sum[i] / kRuns;
    const double variance = sum2[i] / kRuns - mean * mean;
    // Sample variance of 400 normal draws: relative SD sqrt(2/399) = 7 %; allow 4 SD + 5 %.
    EXPECT_NEAR(variance / predicted, 1.0, 0.33) << "scalar " << i;
    EXPECT_NEAR(mean, 0.0, 4 * std::sqrt(predicted / kRuns)) << "scalar " << i;
  }
}

TEST(GaussNewtonMinimizerTest, NoiseShrunkNewtonStepKeepsEachDirectionsSignalFraction) {
  // Eigenvalues 4, 1, 0.25 in a rotated basis; the gradient's projections 2, 1, 0.1 and their
  // noise variances 1 (kept 1 − 1/4), 0 (kept whole) and 0.04 (4 x 0.1²: not kept).
  const Eigen::Matrix3d q = Eigen::AngleAxisd(0.4, Eigen::Vector3d(3, -1, 2).normalized()).matrix();
  const Eigen::Matrix3d h = q * Eigen::Vector3d(4, 1, 0.25).asDiagonal() * q.transpose();
  const Eigen::Vector3d p(2, 1, 0.1);
  const Eigen::Vector3d g = q * p;
  const Eigen::Matrix3d noise = q * Eigen::Vector3d(1, 0, 0.04).asDiagonal() * q.transpose();
  Eigen::VectorXd step;
  int zeroed = -1;
  ASSERT_TRUE(GaussNewtonMinimizer::NoiseShrunkNewtonStep(h, g, noise, 1e-4, &step, &zeroed));
  const Eigen::Vector3d expected = -(q * Eigen::Vector3d(0.75 * 2 / 4.0, 1 / 1.0, 0.0));
  EXPECT_LT((step - expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(zeroed, 1);
  // Without noise: the plain regularised Newton step −H⁻¹ g.
  Eigen::MatrixXd inverse;
  ASSERT_TRUE(GaussNewtonMinimizer::RegularisedInverse(h, 1e-4, &inverse));
  ASSERT_TRUE(GaussNewtonMinimizer::NoiseShrunkNewtonStep(h, g, Eigen::Matrix3d::Zero(), 1e-4,
                                                          &step, &zeroed));
  EXPECT_LT((step + inverse * g).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(zeroed, 0);
  EXPECT_FALSE(GaussNewtonMinimizer::NoiseShrunkNewtonStep(-h, g, noise, 1e-4, &step, &zeroed));
}

// The jaw's failure in miniature: a scalar the loss barely sees (weight 1e-3) whose gradient is
// all noise sits at its optimum. The floored matrix (0.1, 100x its information) turns the noise
// into steps of SD 0.1, a random walk; with the gradient's noise covariance each step is shrunk
// by max(0, 1 − 1/z²), z ~ N(0, 1), which leaves sqrt(E[(z − 1/z)², |z| > 1]) = 0.577 of its RMS
// (the positive-part James–Stein factor for one draw), while the scalars the loss sees converge
// as before.
TEST(GaussNewtonMinimizerTest, ShrinkingNoisyDirectionsDampsTheWalkOfAnUnseenScalar) {
  const std::vector<double> sigma = {0.05, 0.05, 20.0};  // noise of x − a per scalar
  const int kRuns = 400;
  auto run = [&](bool shrink, double* unseen_rms, double* seen_error) {
    double sum2 = 0, seen = 0;
    for (int r = 0; r < kRuns; ++r) {
      NoisyQuadratic q;
      q.w = {1.0, 4.0, 1e-3};
      q.x = {1.5, 0.0, q.a[2]};
      ceres::Problem problem;
      const std::vector<ceres::ResidualBlockId> residuals = {
          problem.AddResidualBlock(new NoisyQuadraticCost(q.a, q.w, &q.e), nullptr, q.x.data())};
      GaussNewtonOptions options;
      options.max_iterations = 30;
      options.average_tail = 0;  // the last iterate: the steps' own scatter
      options.reestimate_distance = 0;
      options.shrink_noisy_directions = shrink;
      GaussNewtonMinimizer gn(&problem, {q.x.data()}, residuals, {true, true, true}, options);
      gn.compute_information = [] {
        return Eigen::Vector3d(1.0, 4.0, 0.1).asDiagonal().toDenseMatrix();
      };
      gn.gradient_covariance = [&] {  // the cost's gradient is w (x − a − e): noise w σ
        Eigen::Vector3d v;
        for (int i = 0; i < 3; ++i) v[i] = q.w[i] * q.w[i] * sigma[i] * sigma[i];
        return v.asDiagonal().toDenseMatrix();
      };
      gn.before_evaluation = [&](int t) {
        for (int i = 0; i < 3; ++i) q.e[i] = sigma[i] * Normal(1000 + r, t, i);
      };
      GaussNewtonState state;
      gn.Minimize(&state);
      sum2 += (q.x[2] - q.a[2]) * (q.x[2] - q.a[2]);
      seen = std::max({seen, std::abs(q.x[0] - q.a[0]), std::abs(q.x[1] - q.a[1])});
    }
    *unseen_rms = std::sqrt(sum2 / kRuns);
    *seen_error = seen;
  };
  double plain_rms = 0, plain_seen = 0, shrunk_rms = 0, shrunk_seen = 0;
  run(false, &plain_rms, &plain_seen);
  run(true, &shrunk_rms, &shrunk_seen);
  // Plain: x − a is AR(1), φ = 1 − 0.5 x 1e-3 / 0.1, innovations 0.5 x 1e-3 x 20 / 0.1 = 0.1;
  // after 30 steps from 0 its variance is 0.01 (1 − φ⁶⁰) / (1 − φ²) = 0.2603 (RMS 0.510).
  // 400 runs: the RMS's relative SE is 1/sqrt(800) = 3.5 %.
  EXPECT_NEAR(plain_rms, 0.510, 0.15 * 0.510);
  std::printf("unseen scalar RMS: plain %.4f, shrunk %.4f\n", plain_rms, shrunk_rms);
  EXPECT_NEAR(shrunk_rms / plain_rms, 0.577, 0.15)
      << "plain " << plain_rms << ", shrunk " << shrunk_rms;
  // The seen scalars: from 1.0 away to the noise's scatter (stationary SD σ/sqrt(3) = 0.029).
  EXPECT_LT(plain_seen, 0.2);
  EXPECT_LT(shrunk_seen, 0.2);
}

TEST(GaussNewtonMinimizerTest, ResumingFromAStateContinuesBitForBit) {
  GaussNewtonOptions options;
  options.max_iterations = 60;
  options.step_fraction = 0.3;
  auto run = [&](NoisyQuadratic* q, GaussNewtonState* state, int stop_after, int* hessians) {
    GaussNewtonMinimizer gn(&q->problem, {q->x.data()}, q->residuals, {true, true, true}, options);
    gn.compute_information = [&] {
      ++*hessians;
      return q->Hessian();
    };
    gn.before_evaluation = [&](int t) {
      for (int i = 0; i < 3; ++i) q->e[i] = 0.1 * Normal(7, t, i);
    };
    gn.after_step = [&](const GaussNewtonIteration& it, const GaussNewtonState&) {
      return it.iteration < stop_after;
    };
    gn.Minimize(state);
  };
  int straight_hessians = 0, split_hessians = 0;
  NoisyQuadratic straight;
  GaussNewtonState sa;
  run(&straight, &sa, 1000, &straight_hessians);
  EXPECT_GT(sa.estimates, 1) << "the start is 1 from the minimum: A is estimated again";
  EXPECT_EQ(straight_hessians, sa.estimates);
  NoisyQuadratic split;
  GaussNewtonState sb;
  run(&split, &sb, 41, &split_hessians);  // a kill inside the averaged tail (steps 30..59)
  ASSERT_EQ(sb.iteration, 42);
  ASSERT_EQ(sb.averaged, 12);
  NoisyQuadratic resumed;
  resumed.x = split.x;
  GaussNewtonState sc = sb;
  run(&resumed, &sc, 1000, &split_hessians);
  EXPECT_EQ(split_hessians, straight_hessians) << "a resumed stage re-estimates where the "
                                                  "straight run did, and not at its start";
  EXPECT_EQ(sc.iteration, 60);
  EXPECT_EQ(resumed.x, straight.x);
  EXPECT_EQ(sc.average, sa.average);
}

TEST(GaussNewtonMinimizerTest, HoldsInactiveScalarsAndSkipsNonFiniteSteps) {
  NoisyQuadratic q;
  GaussNewtonOptions options;
  options.max_iterations = 30;
  GaussNewtonMinimizer gn(&q.problem, {q.x.data()}, q.residuals, {true, false, true}, options);
  EXPECT_EQ(gn.num_active(), 2);
  gn.compute_information = [&] {
    return Eigen::Vector2d(q.w[0], q.w[2]).asDiagonal().toDenseMatrix();
  };
  GaussNewtonState state;
  gn.Minimize(&state);
  EXPECT_EQ(q.x[1], 0.0);
  EXPECT_NEAR(q.x[0], q.a[0], 1e-3);
  EXPECT_NEAR(q.x[2], q.a[2], 1e-3);
  EXPECT_EQ(state.information.size(), 4u);

  NoisyQuadratic n;
  n.x[0] = std::nan("");
  const std::vector<double> before = n.x;
  GaussNewtonMinimizer nan_gn(&n.problem, {n.x.data()}, n.residuals, {true, true, true}, options);
  nan_gn.compute_information = [&] { return n.Hessian(); };
  int skipped = 0;
  nan_gn.after_step = [&](const GaussNewtonIteration& it, const GaussNewtonState&) {
    skipped += it.skipped;
    return it.iteration < 9;
  };
  GaussNewtonState nan_state;
  nan_gn.Minimize(&nan_state);
  EXPECT_EQ(skipped, 10);
  EXPECT_EQ(n.x[1], before[1]);
  EXPECT_EQ(n.x[2], before[2]);
}

// r = sqrt(w) (e^u − x*): linear in the physical x = e^u, so A = w exactly at every point,
// while the Hessian in u, w e^{2u}, changes by 10⁴ between the start and the minimum.
struct ExpResidual {
  double sqrt_w, target;
  template <typename T>
  bool operator()(const T* u, T* r) const {
    r[0] = sqrt_w * (exp(u[0]) - target);
    return true;
  }
};

TEST(GaussNewtonMinimizerTest, ChainAppliesTheTransformsDerivativeAtEveryStep) {
  auto run = [](bool with_chain) {
    const double w = 2.0, target = 3.0;
    double u = std::log(0.01 * target);  // starts where dx/du is a hundredth of the minimum's
    ceres::Problem problem;
    const ceres::ResidualBlockId r = problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<ExpResidual, 1, 1>(new ExpResidual{std::sqrt(w), target}),
        nullptr, &u);
    GaussNewtonOptions options;
    options.max_iterations = 60;
    options.average_tail = 0;
    GaussNewtonMinimizer gn(&problem, {&u}, {r}, {true}, options);
    if (with_chain) {
      gn.compute_information = [&] { return Eigen::MatrixXd::Constant(1, 1, w); };
      gn.chain = [&] { return Eigen::VectorXd::Constant(1, std::exp(u)); };
    } else {  // the same matrix frozen in u at the start (what a fixed H in u would be)
      const double d0 = std::exp(u);
      gn.compute_information = [=] { return Eigen::MatrixXd::Constant(1, 1, w * d0 * d0); };
    }
    GaussNewtonState state;
    gn.Minimize(&state);
    return std::abs(u - std::log(target));
  };
  // ln 100 = 4.6 in clipped steps of 0.3, then η = 0.5 halves the error each step.
  EXPECT_LT(run(true), 1e-9);
  // Frozen at the start, H is 10⁴ too small at the minimum: every step there is 50 times the
  // error, clipped to ±0.3, so the iterate bounces instead of converging.
  EXPECT_GT(run(false), 0.05);
}

TEST(GaussNewtonMinimizerTest, HoldsTheScalarsWhoseRowOfTheMatrixIsZero) {
  NoisyQuadratic q;
  GaussNewtonOptions options;
  options.max_iterations = 40;
  GaussNewtonMinimizer gn(&q.problem, {q.x.data()}, q.residuals, {true, true, true}, options);
  gn.compute_information = [&] {
    Eigen::MatrixXd a = q.Hessian();
    a(0, 1) = a(1, 0) = 0.3;  // a coupling through the held scalar must not leak into a step
    a.row(1).setZero();
    a.col(1).setZero();
    return a;
  };
  GaussNewtonState state;
  gn.Minimize(&state);
  EXPECT_EQ(q.x[1], 0.0) << "held at its start";
  EXPECT_NEAR(q.x[0], q.a[0], 1e-6);
  EXPECT_NEAR(q.x[2], q.a[2], 1e-6);
}

TEST(GaussNewtonMinimizerTest, RegularisedInverseFloorsSmallAndNegativeEigenvalues) {
  // Eigenvalues 4, 1e-9, -2 in a rotated basis: the inverse has 1/4 and twice 1/(1e-4 * 4).
  const Eigen::Matrix3d q = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  const Eigen::Matrix3d h = q * Eigen::Vector3d(4, 1e-9, -2).asDiagonal() * q.transpose();
  Eigen::MatrixXd inv;
  ASSERT_TRUE(GaussNewtonMinimizer::RegularisedInverse(h, 1e-4, &inv));
  const Eigen::Matrix3d expected =
      q * Eigen::Vector3d(0.25, 1 / 4e-4, 1 / 4e-4).asDiagonal() * q.transpose();
  EXPECT_LT((inv - expected).cwiseAbs().maxCoeff(), 1e-9 * expected.cwiseAbs().maxCoeff());
  EXPECT_FALSE(GaussNewtonMinimizer::RegularisedInverse(-h * h, 1e-4, &inv));
  EXPECT_FALSE(GaussNewtonMinimizer::RegularisedInverse(Eigen::Matrix3d::Zero(), 1e-4, &inv));
}

// Issue 14: an iterate must never leave the admissible set (for the photo loss: the dentin inside
// the enamel). Here the minimum of x[2] (2.0) lies outside the set x[2] <= 1.5: every iterate
// stays inside, the end is at its edge, and the other variables still converge.
TEST(GaussNewtonMinimizerTest, StepsThatLeaveTheAdmissibleSetAreShrunk) {
  NoisyQuadratic q;
  GaussNewtonOptions options;
  options.max_iterations = 60;
  options.average_tail = 0;
  GaussNewtonMinimizer gn(&q.problem, {q.x.data()}, q.residuals, {true, true, true}, options);
  gn.compute_information = [&] { return q.Hessian(); };
  gn.admissible = [&] { return q.x[2] <= 1.5; };
  gn.constrained = {false, false, true};
  int shrunk = 0;
  gn.after_step = [&](const GaussNewtonIteration& it, const GaussNewtonState&) {
    EXPECT_LE(q.x[2], 1.5) << "iteration " << it.iteration;
    shrunk += it.admissibility_halvings > 0;
    return true;
  };
  GaussNewtonState state;
  gn.Minimize(&state);
  EXPECT_GT(shrunk, 0);
  EXPECT_NEAR(q.x[0], q.a[0], 1e-6);
  EXPECT_NEAR(q.x[1], q.a[1], 1e-6);
  EXPECT_GT(q.x[2], 1.45);
  EXPECT_LE(q.x[2], 1.5);
}

// A noisy matrix estimate with no positive eigenvalue used to abort the run (CHECK): the
// minimiser now takes steepest-descent steps, says so, and still converges.
TEST(GaussNewtonMinimizerTest, FallsBackToSteepestDescentWhenTheMatrixHasNoPositiveEigenvalue) {
  NoisyQuadratic q;
  GaussNewtonOptions options;
  options.max_iterations = 200;
  options.max_step = 0.2;
  GaussNewtonMinimizer gn(&q.problem, {q.x.data()}, q.residuals, {true, true, true}, options);
  gn.compute_information = [&] { return Eigen::MatrixXd(-q.Hessian()); };
  int fallbacks = 0;
  gn.after_step = [&](const GaussNewtonIteration& it, const GaussNewtonState&) {
    fallbacks += it.gradient_fallback;
    return true;
  };
  GaussNewtonState state;
  gn.Minimize(&state);
  EXPECT_EQ(fallbacks, 200);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(q.x[i], q.a[i], 0.05) << i;
}

// Issue 14: with a matrix 20x too small every plain step overshoots the minimum ninefold, and
// the loss grows without bound. The step test (here with the exact change and a zero standard
// error) rejects such candidates and halves the trust until a step lowers the loss: no iterate
// is worse than the one before it, and the run converges.
TEST(GaussNewtonMinimizerTest, StepTestRejectsCandidatesThatRaiseTheLoss) {
  auto run = [](bool step_test, int* rejected, bool* monotone, double* worst) {
    NoisyQuadratic q;
    GaussNewtonOptions options;
    options.max_iterations = 40;
    options.average_tail = 0;
    options.max_step = 10;
    options.reestimate_distance = 0;
    GaussNewtonMinimizer gn(&q.problem, {q.x.data()}, q.residuals, {true, true, true}, options);
    gn.compute_information = [&] { return Eigen::MatrixXd(0.05 * q.Hessian()); };
    auto f = [&] { return q.NoiseFreeLoss(); };
    double before = f();
    *monotone = true;
    *worst = before;
    if (step_test) {
      gn.candidate_loss_change = [&](double* change, double* se) {
        *change = 0.5 * (f() - before);
        *se = 0;
        return true;
      };
    }
    gn.after_step = [&](const GaussNewtonIteration& it, const GaussNewtonState&) {
      *rejected += it.rejections;
      *monotone = *monotone && f() <= before;
      before = f();
      *worst = std::max(*worst, before);
      return true;
    };
    GaussNewtonState state;
    gn.Minimize(&state);
    return f();
  };
  int rejected = 0;
  bool monotone = false;
  const double start = 1.0 + 4.0 + 0.25;  // f at the start, 1 from the minimum in each scalar
  double worst = 0;
  run(false, &rejected, &monotone, &worst);
  EXPECT_FALSE(monotone);
  EXPECT_GT(worst, 10 * start) << "without the test the overshooting steps make the fit worse";
  const double tested = run(true, &rejected, &monotone, &worst);
  EXPECT_TRUE(monotone) << "an accepted step never raises the loss";
  EXPECT_GE(rejected, 3) << "the first step needs three halvings (factors -9, -4, -1.5)";
  EXPECT_LT(tested, 1e-6 * start);
}

// A candidate whose rise is within acceptance_sds standard errors is taken: noise alone must not
// freeze the run near the optimum.
TEST(GaussNewtonMinimizerTest, StepTestAcceptsARiseWithinItsStandardError) {
  NoisyQuadratic q;
  GaussNewtonOptions options;
  options.max_iterations = 5;
  GaussNewtonMinimizer gn(&q.problem, {q.x.data()}, q.residuals, {true, true, true}, options);
  gn.compute_information = [&] { return q.Hessian(); };
  double reported_change = 0.9;
  gn.candidate_loss_change = [&](double* change, double* se) {
    *change = reported_change;
    *se = 1.0;
    return true;
  };
  int rejected = 0;
  gn.after_step = [&](const GaussNewtonIteration& it, const GaussNewtonState&) {
    rejected += it.rejections;
    return true;
  };
  GaussNewtonState state;
  gn.Minimize(&state);
  EXPECT_EQ(rejected, 0);
  EXPECT_EQ(state.trust, 1.0);
  reported_change = 1.1;  // beyond one SE: every candidate rejected, the point stays
  NoisyQuadratic r;
  const std::vector<double> start = r.x;
  GaussNewtonMinimizer frozen(&r.problem, {r.x.data()}, r.residuals, {true, true, true}, options);
  frozen.compute_information = [&] { return r.Hessian(); };
  frozen.candidate_loss_change = gn.candidate_loss_change;
  int no_step = 0;
  frozen.after_step = [&](const GaussNewtonIteration& it, const GaussNewtonState&) {
    no_step += it.no_step;
    EXPECT_EQ(it.rejections, options.max_rejections + 1);
    return true;
  };
  GaussNewtonState frozen_state;
  frozen.Minimize(&frozen_state);
  EXPECT_EQ(no_step, 5);
  EXPECT_EQ(r.x, start);
  EXPECT_EQ(frozen_state.trust, options.min_trust);
}

// Issue 14: a run whose monitored loss keeps rising goes back to its best iterate with damped
// steps. The matrix is 20x too small and there is no step test: plain steps diverge; with the
// monitor the run reverts, damps the step until it converges, and ends better than its start.
TEST(GaussNewtonMinimizerTest, GoesBackToTheBestIterateWhenTheMonitoredLossKeepsRising) {
  NoisyQuadratic q;
  GaussNewtonOptions options;
  options.max_iterations = 80;
  options.average_tail = 0;
  options.max_step = 10;
  options.reestimate_distance = 0;
  GaussNewtonMinimizer gn(&q.problem, {q.x.data()}, q.residuals, {true, true, true}, options);
  gn.compute_information = [&] { return Eigen::MatrixXd(0.05 * q.Hessian()); };
  auto f = [&] { return q.NoiseFreeLoss(); };
  const double start = f();
  gn.monitored_loss = [&] { return MonitoredLoss{f(), 0.0}; };
  int reverts = 0;
  gn.after_step = [&](const GaussNewtonIteration& it, const GaussNewtonState&) {
    reverts += it.reverted;
    return true;
  };
  GaussNewtonState state;
  gn.Minimize(&state);
  EXPECT_GE(reverts, 1);
  EXPECT_EQ(state.divergence.reverts, reverts);
  EXPECT_LT(state.divergence.damping, 0.2) << "a step factor 1 - 20 x damping must reach |.| < 1";
  EXPECT_LT(f(), 1e-3 * start);
}

TEST(AdamMinimizerTest, GoesBackToTheBestIterateWhenTheMonitoredLossKeepsRising) {
  // A learning rate of 3 on a problem whose minimum is 1-3 away: Adam's steps of ~3 per scalar
  // overshoot and the loss rises; the monitor reverts, damps the rate, and the run settles.
  AnalyticProblem p;
  AdamOptions options;
  options.max_iterations = 400;
  options.learning_rate = 3;
  options.average_tail = 0;
  AdamMinimizer adam(&p.problem, {p.x.data(), p.x.data() + 2}, p.residuals, options);
  const double start = p.MaxError();
  adam.monitored_loss = [&] {
    double cost = 0;
    p.problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
    return MonitoredLoss{cost, 0.0};
  };
  int reverts = 0;
  adam.after_step = [&](const AdamIteration& it, const AdamState&) {
    reverts += it.reverted;
    return true;
  };
  AdamState state;
  adam.Minimize(&state);
  EXPECT_GE(reverts, 1);
  EXPECT_LT(state.divergence.damping, 1.0);
  EXPECT_LT(p.MaxError(), 0.1 * start);
}

TEST(DivergenceMonitorTest, RevertsWhenTheLossesSinceTheBestAverageBeyondTheMargin) {
  DivergenceOptions options;
  options.margin = 0.02;
  options.sds = 3;
  DivergenceState state;
  auto observe = [&](double loss, double at) {
    return ObserveMonitoredLoss(options, loss, 0.0, {at}, &state);
  };
  EXPECT_FALSE(observe(1.0, 0));
  EXPECT_FALSE(observe(0.9, 1));  // new best
  EXPECT_FALSE(observe(0.91, 2));
  EXPECT_FALSE(observe(0.95, 3));          // two since the best
  EXPECT_FALSE(observe(0.8, 4));           // a new best starts the count again
  EXPECT_FALSE(observe(std::nan(""), 5));  // not evaluated: ignored
  EXPECT_FALSE(observe(0.801, 6));
  EXPECT_FALSE(observe(0.802, 7));
  EXPECT_FALSE(observe(0.803, 8)) << "three without a new best, but within 2 %: scatter";
  EXPECT_FALSE(observe(0.79, 9));
  EXPECT_FALSE(observe(0.9, 10));
  EXPECT_FALSE(observe(0.79, 11));  // back to the best's level, not below it
  EXPECT_TRUE(observe(0.9, 12)) << "an oscillation: the last three average 9 % above the best";
  EXPECT_EQ(state.best, std::vector<double>{9});
  EXPECT_EQ(state.reverts, 1);
  EXPECT_EQ(state.damping, 0.5);
  EXPECT_FALSE(observe(0.85, 13)) << "measured again after the revert: counting restarts";
  EXPECT_FALSE(observe(0.95, 14));
  EXPECT_TRUE(observe(1.2, 15)) << "a steady rise";
  EXPECT_EQ(state.damping, 0.25);
  // A rise within 3 standard errors of the loss is noise, however large against the margin.
  EXPECT_FALSE(ObserveMonitoredLoss(options, 1.0, 0.1, {16}, &state));
  EXPECT_FALSE(ObserveMonitoredLoss(options, 1.1, 0.1, {17}, &state));
  EXPECT_FALSE(ObserveMonitoredLoss(options, 1.1, 0.1, {18}, &state)) << "mean 1.07: < 0.85 + 0.3";
  EXPECT_TRUE(ObserveMonitoredLoss(options, 1.5, 0.1, {19}, &state)) << "mean 1.23: > 0.85 + 0.3";
  options.patience = 0;
  EXPECT_FALSE(observe(100, 16)) << "patience 0: off";
}

// Issue 15: Minimize says why it returned (as Ceres' Solver::Summary does).
TEST(MinimizerSummaryTest, SaysWhyMinimizeReturned) {
  NoisyQuadratic q;
  GaussNewtonOptions options;
  options.max_iterations = 10;
  GaussNewtonMinimizer gn(&q.problem, {q.x.data()}, q.residuals, {true, true, true}, options);
  gn.compute_information = [&] { return q.Hessian(); };
  GaussNewtonState state;
  gn.after_step = [](const GaussNewtonIteration& it, const GaussNewtonState&) {
    return it.iteration < 3;
  };
  MinimizerSummary s = gn.Minimize(&state);
  EXPECT_EQ(s.termination, MinimizerTermination::kStoppedByCaller);
  EXPECT_EQ(s.iterations, 4);
  EXPECT_EQ(s.first_cost, 0.5 * (1.0 + 4.0 + 0.25));
  EXPECT_LT(s.last_cost, s.first_cost);
  EXPECT_NE(s.message.find("stopped by the caller"), std::string::npos) << s.message;
  gn.after_step = nullptr;
  s = gn.Minimize(&state);  // resumed: the remaining 6 steps
  EXPECT_EQ(s.termination, MinimizerTermination::kCompleted);
  EXPECT_EQ(s.iterations, 6);
  GaussNewtonMinimizer none(&q.problem, {q.x.data()}, q.residuals, {false, false, false}, options);
  GaussNewtonState none_state;
  EXPECT_EQ(none.Minimize(&none_state).termination, MinimizerTermination::kNothingToFit);

  AnalyticProblem p;
  AdamOptions adam_options;
  adam_options.max_iterations = 5;
  AdamMinimizer adam(&p.problem, {p.x.data(), p.x.data() + 2}, p.residuals, adam_options);
  p.x[0] = std::nan("");
  AdamState adam_state;
  s = adam.Minimize(&adam_state);
  EXPECT_EQ(s.termination, MinimizerTermination::kCompleted);
  EXPECT_EQ(s.skipped, 5);
}

class LineSearchTest : public ::testing::TestWithParam<ceres::LineSearchDirectionType> {};

TEST_P(LineSearchTest, ConvergesOnTheSameCostFunction) {
  AnalyticProblem p;
  ceres::Solver::Options options;
  options.minimizer_type = ceres::LINE_SEARCH;
  options.line_search_direction_type = GetParam();
  options.max_num_iterations = 500;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &p.problem, &summary);
  EXPECT_LT(p.MaxError(), 1e-4) << summary.FullReport();
}

INSTANTIATE_TEST_SUITE_P(Directions, LineSearchTest,
                         ::testing::Values(ceres::LBFGS, ceres::BFGS,
                                           ceres::NONLINEAR_CONJUGATE_GRADIENT));

}  // namespace
}  // namespace ivory
