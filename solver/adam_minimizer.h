// Adam (Kingma & Ba 2015) on a ceres::Problem, through Problem::Evaluate: gradients of the
// Problem's cost ½ Σ r² at the values stored in its parameter blocks. Stochastic by design:
// before each step a hook lets the caller draw fresh Monte Carlo seeds; an optional minibatch
// evaluates a deterministic random subset of the residual blocks (one per photo).
#ifndef IVORY_SOLVER_ADAM_MINIMIZER_H_
#define IVORY_SOLVER_ADAM_MINIMIZER_H_

#include <ceres/ceres.h>

#include <cstdint>
#include <functional>
#include <vector>

#include "solver/divergence_monitor.h"
#include "solver/minimizer_summary.h"

namespace ivory {

// First 0-based step whose resulting iterate enters the average of the last `average_tail`
// fraction of `max_iterations` steps (max_iterations when averaging is off).
int FirstAveragedIteration(double average_tail, int max_iterations);

struct AdamOptions {
  int max_iterations = 100;
  double learning_rate = 0.05;  // step in the unconstrained variables
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-8;
  // Learning rate at iteration t: learning_rate * decay^t * scale of the scalar.
  double decay = 1.0;
  // Per-scalar multiplier of the learning rate (per-group rates), in the order of the free
  // blocks' scalars; empty: 1 for all.
  std::vector<double> scale;
  // Iterate averaging (Polyak & Juditsky 1992): the last `average_tail` fraction of the
  // max_iterations iterates are averaged, and the average replaces the last iterate when the
  // run completes. With Monte Carlo gradients the iterates scatter around the optimum at a
  // spread set by the learning rate; their mean is far closer to it. 0: off.
  double average_tail = 0.5;
  int minibatch = 0;  // residual blocks per step; 0: all
  uint64_t seed = 1;  // of the minibatch draws
  DivergenceOptions divergence;  // on the monitored_loss hook's values (issue 14)
};

// Everything that determines the rest of a run: resuming from it continues bit for bit.
struct AdamState {
  int iteration = 0;  // steps taken
  std::vector<double> m, v;
  int averaged = 0;             // iterates in `average` so far
  std::vector<double> average;  // running mean of the iterates after the averaged steps
  int moments_since = 0;        // step at which m and v were last cleared (a revert)
  DivergenceState divergence;
};

struct AdamIteration {
  int iteration = 0;  // index of this step (0-based)
  double cost = 0;    // ½ Σ r² over the evaluated blocks, scaled to all blocks
  double gradient_norm = 0;
  bool skipped = false;  // non-finite cost or gradient: no step taken
  bool reverted = false;  // diverged: went back to the best monitored iterate first
};

class AdamMinimizer {
 public:
  // `blocks`: the free parameter blocks (their storage is updated in place); `residuals`: the
  // residual blocks that make up the loss.
  AdamMinimizer(ceres::Problem* problem, std::vector<double*> blocks,
                std::vector<ceres::ResidualBlockId> residuals, const AdamOptions& options);

  // Hooks: before each evaluation (e.g. to draw fresh seeds); after each step (return false to
  // stop, e.g. on SIGTERM after a checkpoint).
  std::function<void(int iteration)> before_evaluation;
  std::function<bool(const AdamIteration&, const AdamState&)> after_step;
  // After before_evaluation: the loss to watch for divergence at the current iterate (NaN when
  // not evaluated at this step); unset: no divergence detection.
  std::function<MonitoredLoss()> monitored_loss;
  // Just before each Problem::Evaluate: the residual blocks it evaluates (the minibatch, or
  // all), e.g. so that only their photos are rendered.
  std::function<void(const std::vector<ceres::ResidualBlockId>&)> before_batch_evaluation;

  // Runs until options.max_iterations steps have been taken in total (counting `state`'s);
  // then, with averaging, stores the iterate average in the blocks. Returns early (iterate in
  // the blocks, average in `state`) when after_step asks to stop.
  MinimizerSummary Minimize(AdamState* state);

  // First 0-based step whose resulting iterate enters the average.
  int FirstAveragedStep() const;
  // Stores the iterate average of `state` (if any iterate entered it) in the blocks: what a
  // completed run returns; for a caller that ends a run early on purpose (a time budget).
  void ApplyAverage(const AdamState& state);

  int num_free_scalars() const { return num_scalars_; }

 private:
  std::vector<ceres::ResidualBlockId> DrawBatch(int iteration) const;

  ceres::Problem* problem_;
  std::vector<double*> blocks_;
  std::vector<int> sizes_;
  std::vector<ceres::ResidualBlockId> residuals_;
  AdamOptions options_;
  int num_scalars_ = 0;
};

}  // namespace ivory

#endif  // IVORY_SOLVER_ADAM_MINIMIZER_H_
