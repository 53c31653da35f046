// Stochastic Gauss–Newton on a ceres::Problem: u ← u − η H(u)⁻¹ g, with g the Monte Carlo
// gradient of the Problem's cost (fresh seeds each step, through Problem::Evaluate as for Adam)
// and H(u) = D(u) A D(u) the Gauss–Newton matrix of the cost. A is the matrix in the physical
// variables x(u), estimated once per stage by the caller (for the photo loss: cross products of
// two independent Jacobian renders, solver/information_matrix.h); D = dx/du is the transforms'
// derivative at the current point, applied afresh every step.
//
// Why D every step: the transforms are the strongest nonlinearity the optimiser sees and they
// are known exactly. A surface layer that starts clear sits on the sigmoid's flat tail (u = 5,
// dx/du = 0.007); by u = 3 its dx/du is 7 times larger and its entry of H 45 times. An H frozen
// in u at the start keeps asking for the steps of the flat tail, which the clip then cuts, and
// mis-scales everything coupled to that variable (measured: the study's training loss rose after
// the third step); A in x changes far less along the way.
//
// Why: Adam scales each step by the gradient's RMS, which Monte Carlo noise dominates near the
// optimum; a parameter the photos pin weakly then wanders as far as one they pin hard. H puts
// every direction on the scale the photos determine it on, so the iterates scatter around the
// optimum by the gradient noise mapped through H⁻¹ — the standard error of a fit at the
// solver's spp — and the tail average shrinks that further.
#ifndef IVORY_SOLVER_GAUSS_NEWTON_MINIMIZER_H_
#define IVORY_SOLVER_GAUSS_NEWTON_MINIMIZER_H_

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "solver/divergence_monitor.h"
#include "solver/minimizer_summary.h"

namespace ivory {

struct GaussNewtonOptions {
  int max_iterations = 50;
  double step_fraction = 0.5;  // η: a damped step halves the iterates' noise variance
  // Largest change of any unconstrained variable in one step (larger components are clipped
  // to it): a guard while A, fixed since the stage began, is far from the current point's.
  // Measured on the study's capture: 0.3 held the surface layer on its flat tail for 7 steps
  // (every step clipped); 1 reaches the plateau of the loss in 3.
  double max_step = 1.0;
  // Eigenvalues of H below this fraction of the largest are raised to it: directions the
  // photos barely see move little instead of by the noise divided by almost nothing.
  double min_relative_eigenvalue = 1e-4;
  double average_tail = 0.5;  // as AdamOptions::average_tail
  // With a gradient_covariance hook: each eigendirection k of the (regularised) matrix keeps the
  // fraction max(0, 1 − s_k / p_k²) of its step, p_k the gradient's projection on it and s_k the
  // variance of that projection's Monte Carlo noise (a positive-part James–Stein shrinkage):
  // a direction whose gradient is no larger than its noise does not move, one whose gradient
  // stands well above it moves as before. Without it, a direction the photos barely see (small
  // eigenvalue) takes a step of noise over almost nothing, clipped at the physical limit: on the
  // 14-tooth jaw, whose extinctions and dentin weights have gradients at noise level (|t| ≈ 1
  // over four seeds), Gauss–Newton raised their errors 2.5x in one step (bench/RESULTS.md).
  bool shrink_noisy_directions = false;

  // ---- Safeguards (issue 14). With a candidate_loss_change hook, a step is taken only when the
  // loss at the candidate, rendered with the current point's seeds (common random numbers),
  // did not rise by more than acceptance_sds of the change's standard error; otherwise the
  // step is halved and tried again, up to max_rejections times, and then not taken. The
  // fraction of the step tried (the trust) halves on every rejection and doubles, up to 1,
  // after a step accepted at the first try: a stochastic trust region.
  double acceptance_sds = 1.0;
  // ... or by more than this fraction of the current cost. The test's loss is the image pass's
  // (C − K)², whose expectation also holds the render's variance, which moves with the
  // parameters; near the optimum a Gauss–Newton step changes the loss by less than that bias, so
  // without this tolerance the test blocks the small steps that converge (measured: 6-8 % σt
  // errors instead of < 5 % on tests/recovery_test.cc's sphere at 8 spp). A step that overshoots
  // raises the loss by far more (the runs: 10x in 10 steps).
  double acceptance_relative = 0.02;
  int max_rejections = 3;
  double min_trust = 1.0 / 1024;
  // A is estimated again (compute_information) when an active scalar has moved more than this
  // in u since the estimate, at most every reestimate_min_iterations steps; 0: never. 0.5 is a
  // factor 1.65 in σt: A in the physical variables changes with the point (σt's effect on the
  // image saturates), and a stale A mis-scales the step.
  double reestimate_distance = 0.5;
  int reestimate_min_iterations = 5;
  DivergenceOptions divergence;  // on the monitored_loss hook's values
};

// Everything that determines the rest of a run: resuming from it continues bit for bit.
struct GaussNewtonState {
  int iteration = 0;
  // A: n × n row-major over the active scalars, in the variables `chain` maps to (in u when
  // there is no chain); empty: not yet estimated.
  std::vector<double> information;
  int averaged = 0;
  std::vector<double> average;         // running mean of the active scalars' iterates
  std::vector<double> information_at;  // the active scalars' u where A was estimated
  int estimated_iteration = 0;         // the step at which A was last estimated
  int estimates = 0;                   // A estimated this stage (1 + re-estimates)
  double trust = 1;                    // fraction of the (clipped) step tried first
  int rejected = 0;                    // candidate steps rejected by the CRN test, this stage
  DivergenceState divergence;
};

struct GaussNewtonIteration {
  int iteration = 0;
  double cost = 0;
  double gradient_norm = 0;
  double step_norm = 0;  // max |Δu| of the step taken
  bool clamped = false;  // a component of the step was clipped to max_step
  bool skipped = false;  // non-finite cost or gradient: no step taken
  // The matrix estimate had no positive eigenvalue (a noisy estimate of a flat problem): the
  // step was a scaled steepest-descent step instead, as Ceres falls back rather than aborts.
  bool gradient_fallback = false;
  int admissibility_halvings = 0;  // times the step was halved to stay admissible
  int shrunk_directions = 0;  // eigendirections whose step shrinkage zeroed (gradient ≤ noise)
  int rejections = 0;         // candidates the common-random-number test rejected at this step
  bool no_step = false;       // every candidate rejected: the point did not move
  double loss_change = 0;     // Δ cost of the taken (or last rejected) candidate, and its SE
  double loss_change_se = 0;
  bool reverted = false;     // diverged: went back to the best monitored iterate first
  bool reestimated = false;  // A was estimated again before this step
};

class GaussNewtonMinimizer {
 public:
  // `blocks`: the free parameter blocks; `active`: one flag per scalar of those blocks (in
  // order), false for scalars held at their value inside a free block (the phase functions).
  GaussNewtonMinimizer(ceres::Problem* problem, std::vector<double*> blocks,
                       std::vector<ceres::ResidualBlockId> residuals, std::vector<bool> active,
                       const GaussNewtonOptions& options);

  // Called once when the state has no A: the Gauss–Newton matrix of the cost (½ Σ r²) over the
  // active scalars at the current values, n_active × n_active, with respect to x(u). A scalar
  // whose row of A is all zero is held (no step; left out of the inverse).
  std::function<Eigen::MatrixXd()> compute_information;
  // D = dx/du of the active scalars at the current point (n_active); unset: x = u, D = 1.
  std::function<Eigen::VectorXd()> chain;
  // After the cost and gradient are evaluated: the covariance of the gradient's Monte Carlo
  // noise over the active scalars (n_active × n_active, in u); used by shrink_noisy_directions.
  std::function<Eigen::MatrixXd()> gradient_covariance;
  // Whether the current values are admissible (the dentin inside the enamel); unset: always.
  // When a step ends outside, its components on the `constrained` active scalars (all when
  // empty) are halved, up to 12 times, and otherwise dropped; the other components stand.
  std::function<bool()> admissible;
  std::vector<bool> constrained;
  // Per active scalar, the largest |Δu| of a step from the current point (physical step
  // limits, solver/physical_step_limits.h); applied with max_step, component by component.
  std::function<Eigen::VectorXd()> max_step_per_scalar;
  // With the candidate in the blocks and the seeds of the current step: the change of the cost
  // from the current point (candidate − current) and its standard error; false when the
  // candidate could not be evaluated (rejected). Unset: every step is taken.
  std::function<bool(double* change, double* standard_error)> candidate_loss_change;
  // After before_evaluation: the loss to watch for divergence at the current point (NaN when not
  // evaluated at this step). Unset: no divergence detection.
  std::function<MonitoredLoss()> monitored_loss;
  std::function<void(int iteration)> before_evaluation;
  std::function<bool(const GaussNewtonIteration&, const GaussNewtonState&)> after_step;

  // As AdamMinimizer::Minimize.
  MinimizerSummary Minimize(GaussNewtonState* state);
  int FirstAveragedStep() const;
  void ApplyAverage(const GaussNewtonState& state);  // as AdamMinimizer::ApplyAverage
  int num_active() const { return num_active_; }

  // The Gauss–Newton matrix in u at the current point: D A D.
  Eigen::MatrixXd HessianInU(const GaussNewtonState& state) const;
  // The regularised inverse used for the steps (eigenvalues floored as the options say); false
  // when h has no positive eigenvalue (no scale to floor against).
  static bool RegularisedInverse(const Eigen::MatrixXd& h, double min_relative_eigenvalue,
                                 Eigen::MatrixXd* inverse);
  // −H⁻¹ g with H regularised as RegularisedInverse, each eigendirection's component shrunk by
  // max(0, 1 − s_k / p_k²) (shrink_noisy_directions); *zeroed counts the directions shrunk to 0.
  // False when h has no positive eigenvalue.
  static bool NoiseShrunkNewtonStep(const Eigen::MatrixXd& h, const Eigen::VectorXd& g,
                                    const Eigen::MatrixXd& gradient_covariance,
                                    double min_relative_eigenvalue, Eigen::VectorXd* step,
                                    int* zeroed);

 private:
  std::vector<double*> ActiveScalars() const;

  ceres::Problem* problem_;
  std::vector<double*> blocks_;
  std::vector<int> sizes_;
  std::vector<ceres::ResidualBlockId> residuals_;
  std::vector<bool> active_;
  GaussNewtonOptions options_;
  int num_scalars_ = 0, num_active_ = 0;
};

}  // namespace ivory

#endif  // IVORY_SOLVER_GAUSS_NEWTON_MINIMIZER_H_
