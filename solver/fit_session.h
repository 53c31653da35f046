// A whole fit: the stage schedule (paper Fig. 9), Adam or Ceres line search on one
// PhotoProblem, the shared convergence log, checkpoints, resume, and SIGINT/SIGTERM. Under
// mpirun every process runs the same session (the photos' renders shared out by
// SceneEvaluator::EvaluatePhotos); the first process writes the checkpoints, and a stop is
// agreed by all.
#ifndef IVORY_SOLVER_FIT_SESSION_H_
#define IVORY_SOLVER_FIT_SESSION_H_

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "render/progress_bar.h"
#include "solver/adam_minimizer.h"
#include "solver/checkpoint.h"
#include "solver/convergence_log.h"
#include "solver/divergence_monitor.h"
#include "solver/fit_schedule.h"
#include "solver/gauss_newton_minimizer.h"
#include "solver/photo_problem.h"
#include "solver/physical_step_limits.h"
#include "solver/scene_evaluator.h"

namespace ivory {

// The minimisers a session can run. Names (--optimizer, solver_state.json): gauss_newton,
// adam, lbfgs, ncg, bfgs.
enum class Optimizer { kGaussNewton, kAdam, kLbfgs, kNcg, kBfgs };
const char* OptimizerName(Optimizer optimizer);
// False with *error ("unknown optimizer 'x': expected ...") for a name that is none of them.
bool ParseOptimizer(const std::string& name, Optimizer* optimizer, std::string* error);

struct FitOptions {
  Optimizer optimizer = Optimizer::kGaussNewton;
  std::vector<FitStage> schedule;
  AdamOptions adam;                 // max_iterations is taken from each stage
  GaussNewtonOptions gauss_newton;  // likewise
  // Samples per pixel of each of the two Jacobian renders per training photo from which
  // Gauss–Newton estimates its matrix at the start of a stage.
  int hessian_spp = 64;
  // The estimate's diagonal gets this many of its own noise SDs added (a ridge): a direction the
  // estimate cannot tell from its noise must not get a huge step from the noise's near-zero
  // eigenvalues. The noise SD of H_ii is sqrt(Σ_rows (J₁J₂)²) (InformationEstimate).
  double hessian_ridge_sds = 3.0;
  // Scalars whose information z (H_ii over its noise SD) is below this are held at their value
  // for the stage: the photos do not tell them from the renders' noise, so a step could only move
  // them by noise. 0: off (every scalar moves).
  double hessian_hold_below_z = 0.0;
  // Off-diagonal elements of the estimate within this many of their own noise SDs of zero
  // (InformationEstimate::element_null_variance) are set to zero. A noisy coupling between a
  // scalar the photos see strongly (an albedo) and one they barely see (an extinction under
  // frontal lights) is scaled by the first's large Jacobian and divided by the second's small
  // curvature: it turns the first's step into a large, random step of the second. 0: off.
  double hessian_threshold_sds = 0.0;
  // Per-group multipliers of Adam's learning rate (enamel, dentin, shape, surface, gums,
  // diffuse), by the group of the parameter block.
  double lr_scale_shape = 0.5;
  double lr_scale_surface = 0.5;
  int checkpoint_every = 5;  // iterations; also at the end and on a stop request
  int holdout_every = 1;     // evaluate the held-out photos every N iterations
  std::string out_dir;
  bool resume = false;
  bool progress = true;  // progress bar on stderr
  // When a stop request ends an Adam or Gauss–Newton stage inside its averaged tail, return
  // (and checkpoint) the average of the tail so far instead of the last iterate. For runs cut
  // by a time budget (the recovery study); such a checkpoint does not resume bit for bit.
  bool average_on_stop = false;
  // Wall-clock budget of one Run call, seconds (0: none). When it is spent the session ends as
  // on a stop request: at the end of the iteration in progress, checkpointed, *interrupted set,
  // stop_reason() kTimeBudget.
  double max_seconds = 0;

  // ---- Safeguards (issue 14): a default solve must not make a fit worse.
  // Gauss–Newton takes a step only when the training loss at the candidate, rendered with the
  // step's own seeds, did not rise beyond its standard error (GaussNewtonOptions::acceptance_sds).
  bool step_test = true;
  // The step test's loss without the render's own variance: the current point and each
  // candidate rendered twice at half the spp with two independent seeds (common to both
  // points), ρ̂ = (1/M) Σ (C₁ − K)(C₂ − K), whose expectation is (E[C] − K)² alone. The plain
  // test's (C − K)² also holds Var C, which grows with σt and the albedo: near the optimum a step
  // toward the truth can raise it by more than it lowers the bias, and the test then rejects it
  // (measured on scripts/demo.sh's capture with a 128-spp matrix). Costs about one image pass
  // more per iteration.
  bool step_test_variance_free = false;
  PhysicalStepLimits step_limits;  // Gauss–Newton's largest step per parameter, in its own terms
  // Both stochastic minimisers watch the held-out loss (a fixed seed) and go back to the best
  // iterate, damped, when it keeps rising. Needs held-out photos and holdout_every > 0.
  DivergenceOptions divergence;

  // True when every setting is in range; otherwise false with *error holding one line per
  // violated condition, naming the setting and its value. FitSession::Run refuses invalid
  // options; callers that take settings from users (ivory_solve, the recovery study) call it
  // first.
  bool IsValid(std::string* error) const;
};

// Set by the SIGINT/SIGTERM/SIGUSR1 handler that InstallStopHandlers() installs; the session
// checkpoints and returns at the end of the current iteration.
extern std::atomic<bool> g_stop_requested;
void InstallStopHandlers();

// What the safeguards did in a run (this process's part of it), for the log and the report.
struct SafeguardCounts {
  int rejected_steps = 0;         // candidates the step test rejected
  int no_step_iterations = 0;     // iterations whose every candidate was rejected
  int reverts = 0;                // returns to the best iterate (divergence)
  int reestimates = 0;            // Gauss–Newton matrices estimated again
  int admissibility_shrinks = 0;  // steps shrunk to keep the dentin inside the enamel
  int clamped_steps = 0;          // steps with a component at its physical limit
  std::string ToString() const;   // one line
};

// Why a Run ended before its schedule did.
enum class StopReason { kNone, kStopRequest, kTimeBudget };

class FitSession {
 public:
  // `original`: the scene as loaded (fit.json is written from it); `evaluator`: the working
  // (possibly downsampled) capture; `training` and `holdout`: photo indices.
  FitSession(const Scene& original, SceneEvaluator* evaluator, std::vector<int> training,
             std::vector<int> holdout, const FitOptions& options);

  // Runs (or resumes) the schedule. Returns false with *error on failure; *interrupted is set
  // when a stop request ended the run early (after a checkpoint).
  bool Run(bool* interrupted, std::string* error);

  const std::vector<ConvergenceRow>& rows() const { return rows_; }
  const std::vector<double>& initial_physical() const { return initial_physical_; }
  std::vector<double> final_physical() const;
  std::vector<bool> FreeMaskOfAllStages() const;
  double HoldoutLoss();  // at the evaluator's current parameters and base seed
  // The same, with its Monte Carlo standard error from the spread of the pixel batches.
  MonitoredLoss HoldoutLossWithError();
  const SafeguardCounts& safeguards() const { return safeguards_; }
  StopReason stop_reason() const { return stop_reason_; }

 private:
  bool RunAdamStage(int stage, bool* interrupted, std::string* error);
  // The stochastic minimisers' hooks. Before step t: the evaluator at the Problem's values,
  // the held-out loss when due (returned, NaN otherwise), fresh seeds.
  double BeginStochasticStep(int stage, int t, double* holdout_se);
  // After a step (cost = ½ ρ, so train = ρ): log, progress, checkpoint, stop request and time
  // budget.
  struct StepRecord {
    int step = 0;        // the step's index in the stage
    int steps_done = 0;  // steps of the stage completed, this one included
    int first = 0;       // the stage's first step in this Run (a resumed stage starts part way)
    double train = 0, holdout = 0;
    bool skipped = false;
    std::string note;  // appended to the progress line
  };
  // The record of a stochastic minimiser's iteration (AdamIteration, GaussNewtonIteration).
  template <typename Iteration>
  static StepRecord RecordOf(const Iteration& it, int steps_done, int first, double holdout,
                             std::string note);
  enum class StepEnd { kContinue, kStop, kWriteFailed };  // kStop: checkpointed, stop_reason_
  StepEnd EndStochasticStep(int stage, const StepRecord& record, ProgressBar* bar,
                            std::string* error);
  // A stop request or a spent time budget (sets stop_reason_).
  bool StopDue();
  // After Minimize: logs the summary; on an early stop sets *interrupted and (average_on_stop)
  // applies the tail average; the evaluator follows the blocks. False when a checkpoint failed.
  bool EndStochasticStage(int stage, const MinimizerSummary& summary, StepEnd end,
                          const std::function<void()>& apply_average, bool* interrupted);
  bool RunGaussNewtonStage(int stage, bool* interrupted, std::string* error);
  // The Gauss–Newton matrix of the cost ½ Σ ρ_i over the active scalars (layout indices), in
  // physical values (the minimiser applies dx/du).
  Eigen::MatrixXd GaussNewtonMatrix(int stage, const std::vector<int>& scalars) const;
  bool RunLineSearchStage(int stage, bool* interrupted, std::string* error);
  void AppendRow(int stage, double train_loss, double holdout_loss, const std::vector<double>& u);
  bool Checkpoint(std::string* error);
  bool WriteConvergenceCsv(std::string* error) const;
  bool LoadConvergenceCsv(std::string* error);
  double Elapsed() const;
  // The layout blocks whose storage is in `free` (SetFitGroups' order: the layout's).
  std::vector<const ParameterBlock*> FreeBlocksInOrder(const std::vector<double*>& free) const;
  std::vector<double> LearningRateScales(const std::vector<double*>& free,
                                         const FitGroups& groups) const;

  const Scene& original_;
  SceneEvaluator* evaluator_;
  std::vector<int> training_, holdout_;
  FitOptions options_;
  std::unique_ptr<PhotoProblem> problem_;
  SolverState state_;
  std::vector<ConvergenceRow> rows_;
  std::vector<double> initial_physical_;
  double holdout_normaliser_ = 1;
  double seconds_at_start_ = 0;  // from a resumed state
  std::chrono::steady_clock::time_point start_;
  uint64_t base_seed_ = 1;
  int last_checkpoint_iteration_ = -1;
  SafeguardCounts safeguards_;
  StopReason stop_reason_ = StopReason::kNone;
};

}  // namespace ivory

#endif  // IVORY_SOLVER_FIT_SESSION_H_
