// Adam and Ceres' line search on analytic functions, through a cost function of the same shape
// as PhotoCostFunction: one residual r = sqrt(f(x)) with Jacobian ∇f / (2 r).
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <cmath>

#include "solver/adam_minimizer.h"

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
