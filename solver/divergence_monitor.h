// Notices a stochastic solve that is getting worse (issue 14): the monitored loss (the held-out
// photos at a fixed seed, so a deterministic function of the parameters) has not improved on its
// best for `patience` evaluations and their mean exceeds the best by more than `margin`. That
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
  double margin = 0.02;  // relative to the best loss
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
bool ObserveMonitoredLoss(const DivergenceOptions& options, double loss,
                          const std::vector<double>& point, DivergenceState* state);

}  // namespace ivory

#endif  // IVORY_SOLVER_DIVERGENCE_MONITOR_H_
