// Notices a stochastic solve that is getting worse (issue 14): the monitored loss (the held-out
// photos at a fixed seed, so a deterministic function of the parameters) has not improved on its
// best for `patience` evaluations and their mean exceeds the best by more than `margin` and by
// more than `sds` standard errors of the loss (a fixed-seed loss at a few spp moves with the
// parameters by its own noise). That
// catches a run that rises and one that oscillates between a good and a bad point (a step that
// overshoots the minimum by a constant factor), while a converged run's scatter around its best
// stays inside the margin. The caller then goes back to the best iterate and damps its steps
// (the state's `damping`), and says so.
#ifndef IVORY_SOLVER_DIVERGENCE_MONITOR_H_
#define IVORY_SOLVER_DIVERGENCE_MONITOR_H_

#include <vector>

namespace ivory {

struct DivergenceOptions {
  int patience = 3;      // evaluations without a new best; 0: off
  // Relative to the best loss. 2 % reverted a converging run 5 times in 30 iterations on
  // tests/recovery_test.cc's sphere at 8 spp; the robustness suite's incisor rose 55 % above its
  // best after a matrix re-estimate, which 3 standard errors of the (pixel-batch) noise did not
  // flag: that estimate counts the spread of the model's residuals over pixels, not only the
  // render's noise.
  double margin = 0.1;
  double sds = 1;  // standard errors of the monitored loss
  double damping = 0.5;  // factor on the step (Gauss–Newton) or learning rate (Adam) per revert
};

// Part of a minimiser's state (checkpointed): resuming continues the same decisions.
struct DivergenceState {
  bool has_best = false;
  double best_loss = 0;
  std::vector<double> best;    // the iterate with best_loss (the minimiser's active scalars)
  std::vector<double> recent;  // the losses since the best (the last `patience` of them)
  int reverts = 0;
  double damping = 1;  // product of the dampings applied so far
};

// Records `loss` at `point`. True when the run has diverged: then state->best is the point to
// go back to, and the state is already updated (damping applied, `recent` cleared). A
// non-finite loss (not evaluated this iteration) is ignored.
// `standard_error`: of `loss` (its Monte Carlo noise; 0 when unknown).
bool ObserveMonitoredLoss(const DivergenceOptions& options, double loss, double standard_error,
                          const std::vector<double>& point, DivergenceState* state);

// What a minimiser's monitored_loss hook returns: NaN when not evaluated at this step.
struct MonitoredLoss {
  double loss = 0;
  double standard_error = 0;
};

}  // namespace ivory

#endif  // IVORY_SOLVER_DIVERGENCE_MONITOR_H_
