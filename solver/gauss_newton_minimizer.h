// Stochastic Gauss–Newton on a ceres::Problem: u ← u − η H⁻¹ g, with g the Monte Carlo
// gradient of the Problem's cost (fresh seeds each step, through Problem::Evaluate as for Adam)
// and H the Gauss–Newton matrix of the cost, estimated once per stage by the caller (for the
// photo loss: cross products of two independent Jacobian renders, solver/information_matrix.h).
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

namespace ivory {

struct GaussNewtonOptions {
  int max_iterations = 50;
  double step_fraction = 0.5;  // η: a damped step halves the iterates' noise variance
  // Largest change of any unconstrained variable in one step (larger components are clipped
  // to it): a guard while the fixed H is far from the current point's.
  double max_step = 0.3;
  // Eigenvalues of H below this fraction of the largest are raised to it: directions the
  // photos barely see move little instead of by the noise divided by almost nothing.
  double min_relative_eigenvalue = 1e-4;
  double average_tail = 0.5;  // as AdamOptions::average_tail
};

// Everything that determines the rest of a run: resuming from it continues bit for bit.
struct GaussNewtonState {
  int iteration = 0;
  std::vector<double> hessian;  // n × n row-major over the active scalars; empty: not yet
  int averaged = 0;
  std::vector<double> average;  // running mean of the active scalars' iterates
};

struct GaussNewtonIteration {
  int iteration = 0;
  double cost = 0;
  double gradient_norm = 0;
  double step_norm = 0;  // max |Δu| of the step taken
  bool clamped = false;  // a component of the step was clipped to max_step
  bool skipped = false;  // non-finite cost or gradient: no step taken
};

class GaussNewtonMinimizer {
 public:
  // `blocks`: the free parameter blocks; `active`: one flag per scalar of those blocks (in
  // order), false for scalars held at their value inside a free block (the phase functions).
  GaussNewtonMinimizer(ceres::Problem* problem, std::vector<double*> blocks,
                       std::vector<ceres::ResidualBlockId> residuals, std::vector<bool> active,
                       const GaussNewtonOptions& options);

  // Called once when the state has no H: the Gauss–Newton matrix of the cost (½ Σ r²) over the
  // active scalars at the current values, n_active × n_active.
  std::function<Eigen::MatrixXd()> compute_hessian;
  std::function<void(int iteration)> before_evaluation;
  std::function<bool(const GaussNewtonIteration&, const GaussNewtonState&)> after_step;

  // As AdamMinimizer::Minimize.
  void Minimize(GaussNewtonState* state);
  int FirstAveragedStep() const;
  void ApplyAverage(const GaussNewtonState& state);  // as AdamMinimizer::ApplyAverage
  int num_active() const { return num_active_; }

  // The regularised inverse used for the steps (eigenvalues floored as the options say).
  static Eigen::MatrixXd RegularisedInverse(const Eigen::MatrixXd& h,
                                            double min_relative_eigenvalue);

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
