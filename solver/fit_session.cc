#include "solver/fit_session.h"

#include <glog/logging.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include "data/file_util.h"
#include "data/scene_parameters.h"
#include "model/parameter_transforms.h"
#include "render/progress_bar.h"
#include "solver/dentin_admissibility.h"
#include "solver/distributed.h"
#include "solver/information_matrix.h"

namespace ivory {

std::atomic<bool> g_stop_requested{false};

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Set by InstallStopHandlers on the first of several processes: under mpirun a SIGTERM also
// comes when another process of the job died, and the job ends without a last checkpoint.
bool g_say_why_stopped = false;
constexpr char kDistributedStopMessage[] =
    "ivory_solve: stop requested (SIGINT/SIGTERM); if another process of the job died, the job "
    "ends now: the last checkpoint in --out is intact, continue with --resume\n";

extern "C" void HandleStopSignal(int signal) {
  g_stop_requested.store(true);
  if (g_say_why_stopped && signal != SIGUSR1) {
    // write(2) is async-signal-safe; nothing to do if it fails.
    [[maybe_unused]] const ssize_t written =
        write(STDERR_FILENO, kDistributedStopMessage, sizeof(kDistributedStopMessage) - 1);
  }
}

std::string FormatLoss(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.4e", v);
  return buf;
}

}  // namespace

void InstallStopHandlers() {
  const ProcessGroup& group = ProcessGroup::World();
  g_say_why_stopped = group.size() > 1 && group.root();
  std::signal(SIGINT, HandleStopSignal);
  std::signal(SIGTERM, HandleStopSignal);
  // mpirun kills the job on SIGINT/SIGTERM but forwards SIGUSR1 to every process: the way to
  // stop a distributed solve at a checkpoint.
  std::signal(SIGUSR1, HandleStopSignal);
}

FitSession::FitSession(const Scene& original, SceneEvaluator* evaluator, std::vector<int> training,
                       std::vector<int> holdout, const FitOptions& options)
    : original_(original),
      evaluator_(evaluator),
      training_(std::move(training)),
      holdout_(std::move(holdout)),
      options_(options) {
  evaluator_->set_normaliser(std::max(1.0, evaluator_->CountValid(training_)));
  holdout_normaliser_ = std::max(1.0, evaluator_->CountValid(holdout_));
  base_seed_ = evaluator_->options().render.seed == 0 ? evaluator_->scene().render.seed
                                                      : evaluator_->options().render.seed;
  initial_physical_ = ToPhysical(evaluator_->Unconstrained(), evaluator_->layout());
  state_.optimizer = OptimizerName(options_.optimizer);
  state_.u = evaluator_->Unconstrained();
}

double FitSession::Elapsed() const {
  return seconds_at_start_ +
         std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

std::vector<double> FitSession::final_physical() const {
  return ToPhysical(state_.u, evaluator_->layout());
}

std::vector<bool> FitSession::FreeMaskOfAllStages() const {
  const ParameterLayout& layout = evaluator_->layout();
  std::vector<bool> mask(layout.size(), false);
  for (const FitStage& stage : options_.schedule) {
    const std::vector<bool> m = PhotoProblem::FreeMask(layout, stage.groups);
    for (int i = 0; i < layout.size(); ++i) mask[i] = mask[i] || m[i];
  }
  return mask;
}

double FitSession::HoldoutLoss() { return HoldoutLossWithError().loss; }

MonitoredLoss FitSession::HoldoutLossWithError() {
  if (holdout_.empty()) return {kNaN, 0};
  const uint64_t seed = evaluator_->options().render.seed;
  evaluator_->set_seed(base_seed_);
  std::array<double, kLossBatches> batches{};
  double sum = 0;
  for (const PhotoEvaluation& e : evaluator_->EvaluatePhotos(holdout_, false)) {
    sum += e.loss;
    for (int b = 0; b < kLossBatches; ++b) batches[b] += e.batch_loss[b];
  }
  evaluator_->set_seed(seed);
  const double scale = evaluator_->normaliser() / holdout_normaliser_;
  return {sum * scale, scale * BatchSumStandardError(batches)};
}

void FitSession::AppendRow(int stage, double train_loss, double holdout_loss,
                           const std::vector<double>& u) {
  ConvergenceRow row;
  row.iteration = state_.iteration;
  row.seconds = Elapsed();
  row.stage = stage;
  row.train_loss = train_loss;
  row.holdout_loss = holdout_loss;
  row.physical = ToPhysical(u, evaluator_->layout());
  rows_.push_back(std::move(row));
}

bool FitSession::WriteConvergenceCsv(std::string* error) const {
  const ParameterLayout& layout = evaluator_->layout();
  std::vector<std::string> names;
  for (int i = 0; i < layout.size(); ++i) names.push_back(layout.name(i));
  return WriteFileAtomic(options_.out_dir + "/convergence.csv", FormatConvergenceCsv(names, rows_),
                         error);
}

bool FitSession::LoadConvergenceCsv(std::string* error) {
  const std::string path = options_.out_dir + "/convergence.csv";
  std::ifstream in(path, std::ios::binary);
  if (!in) return true;  // nothing logged yet
  std::stringstream text;
  text << in.rdbuf();
  return ParseConvergenceCsv(text.str(), path, state_.iteration, evaluator_->layout().size(),
                             &rows_, error);
}

bool FitSession::Checkpoint(std::string* error) {
  state_.u = evaluator_->Unconstrained();
  state_.seconds = Elapsed();
  const std::vector<double> x = ToPhysical(state_.u, evaluator_->layout());
  // Every process holds the same state; the first one writes it.
  const ProcessGroup& group = ProcessGroup::World();
  bool ok = true;
  if (group.root()) {
    ok = WriteFitScene(options_.out_dir, original_, evaluator_->layout(), x, error) &&
         WriteSolverState(options_.out_dir + "/solver_state.json", state_, error) &&
         WriteConvergenceCsv(error);
  }
  if (!group.RootsValue(ok)) {
    if (!group.root()) *error = "rank 0 could not write the checkpoint";
    return false;
  }
  last_checkpoint_iteration_ = state_.iteration;
  return true;
}

std::vector<const ParameterBlock*> FitSession::FreeBlocksInOrder(
    const std::vector<double*>& free) const {
  std::vector<const ParameterBlock*> blocks;
  for (const ParameterBlock& b : evaluator_->layout().blocks()) {
    const double* p = problem_->u().data() + b.offset;
    if (std::find(free.begin(), free.end(), p) != free.end()) blocks.push_back(&b);
  }
  return blocks;
}

std::vector<double> FitSession::LearningRateScales(const std::vector<double*>& free,
                                                   const FitGroups& groups) const {
  std::vector<double> scales;
  const std::vector<bool> mask = PhotoProblem::FreeMask(evaluator_->layout(), groups);
  for (const ParameterBlock* b : FreeBlocksInOrder(free)) {
    double s = 1.0;
    if (b->name.find(".dentin_weights") != std::string::npos) s = options_.lr_scale_shape;
    if (b->name.find(".surface") != std::string::npos) s = options_.lr_scale_surface;
    // A zero step holds what is not fitted inside a free block (the phase functions).
    for (int i = 0; i < b->size; ++i) scales.push_back(mask[b->offset + i] ? s : 0.0);
  }
  return scales;
}

namespace {

constexpr std::pair<Optimizer, const char*> kOptimizerNames[] = {
    {Optimizer::kGaussNewton, "gauss_newton"},
    {Optimizer::kAdam, "adam"},
    {Optimizer::kLbfgs, "lbfgs"},
    {Optimizer::kNcg, "ncg"},
    {Optimizer::kBfgs, "bfgs"}};

}  // namespace

const char* OptimizerName(Optimizer optimizer) {
  for (const auto& [o, name] : kOptimizerNames) {
    if (o == optimizer) return name;
  }
  LOG(FATAL) << "unknown Optimizer " << static_cast<int>(optimizer);
  return "";
}

bool ParseOptimizer(const std::string& name, Optimizer* optimizer, std::string* error) {
  std::string expected;
  for (const auto& [o, n] : kOptimizerNames) {
    if (name == n) {
      *optimizer = o;
      return true;
    }
    expected += std::string(expected.empty() ? "" : ", ") + n;
  }
  *error = "unknown optimizer '" + name + "': expected " + expected;
  return false;
}

bool FitOptions::IsValid(std::string* error) const {
  std::ostringstream out;
  auto need = [&](bool ok, const std::string& what, double value) {
    if (!ok) out << (out.tellp() > 0 ? "\n" : "") << what << " (is " << value << ")";
  };
  if (schedule.empty()) out << "schedule: no stage to run";
  for (size_t i = 0; i < schedule.size(); ++i) {
    need(schedule[i].iterations >= 0, "schedule[" + std::to_string(i) + "].iterations >= 0",
         schedule[i].iterations);
  }
  need(adam.learning_rate > 0, "adam.learning_rate > 0", adam.learning_rate);
  need(adam.decay > 0 && adam.decay <= 1, "0 < adam.decay <= 1", adam.decay);
  need(adam.average_tail >= 0 && adam.average_tail <= 1, "0 <= adam.average_tail <= 1",
       adam.average_tail);
  need(adam.minibatch >= 0, "adam.minibatch >= 0", adam.minibatch);
  need(gauss_newton.step_fraction > 0 && gauss_newton.step_fraction <= 1,
       "0 < gauss_newton.step_fraction <= 1", gauss_newton.step_fraction);
  need(gauss_newton.max_step > 0, "gauss_newton.max_step > 0", gauss_newton.max_step);
  need(gauss_newton.min_relative_eigenvalue > 0, "gauss_newton.min_relative_eigenvalue > 0",
       gauss_newton.min_relative_eigenvalue);
  need(gauss_newton.average_tail >= 0 && gauss_newton.average_tail <= 1,
       "0 <= gauss_newton.average_tail <= 1", gauss_newton.average_tail);
  need(hessian_spp >= 1, "hessian_spp >= 1", hessian_spp);
  need(hessian_ridge_sds >= 0, "hessian_ridge_sds >= 0", hessian_ridge_sds);
  need(hessian_hold_below_z >= 0, "hessian_hold_below_z >= 0", hessian_hold_below_z);
  need(hessian_threshold_sds >= 0, "hessian_threshold_sds >= 0", hessian_threshold_sds);
  need(lr_scale_shape >= 0, "lr_scale_shape >= 0", lr_scale_shape);
  need(lr_scale_surface >= 0, "lr_scale_surface >= 0", lr_scale_surface);
  need(checkpoint_every >= 1, "checkpoint_every >= 1", checkpoint_every);
  need(holdout_every >= 0, "holdout_every >= 0 (0: never)", holdout_every);
  need(gauss_newton.acceptance_sds >= 0, "gauss_newton.acceptance_sds >= 0",
       gauss_newton.acceptance_sds);
  need(gauss_newton.max_rejections >= 0, "gauss_newton.max_rejections >= 0",
       gauss_newton.max_rejections);
  need(gauss_newton.reestimate_distance >= 0, "gauss_newton.reestimate_distance >= 0 (0: never)",
       gauss_newton.reestimate_distance);
  need(step_limits.sigma_t_relative > 0, "step_limits.sigma_t_relative > 0",
       step_limits.sigma_t_relative);
  need(step_limits.one_minus_albedo_relative > 0, "step_limits.one_minus_albedo_relative > 0",
       step_limits.one_minus_albedo_relative);
  need(step_limits.phase_absolute > 0, "step_limits.phase_absolute > 0",
       step_limits.phase_absolute);
  need(step_limits.fraction_absolute > 0, "step_limits.fraction_absolute > 0",
       step_limits.fraction_absolute);
  need(step_limits.surface_mm > 0, "step_limits.surface_mm > 0", step_limits.surface_mm);
  need(divergence.patience >= 0, "divergence.patience >= 0 (0: off)", divergence.patience);
  need(divergence.margin >= 0, "divergence.margin >= 0", divergence.margin);
  need(divergence.damping > 0 && divergence.damping <= 1, "0 < divergence.damping <= 1",
       divergence.damping);
  if (out_dir.empty()) out << (out.tellp() > 0 ? "\n" : "") << "out_dir: empty";
  if (out.tellp() == 0) return true;
  *error = out.str();
  return false;
}

std::string SafeguardCounts::ToString() const {
  std::ostringstream out;
  out << rejected_steps << " candidate step(s) rejected by the step test, " << no_step_iterations
      << " iteration(s) without a step, " << reverts << " return(s) to the best iterate, "
      << reestimates << " matrix re-estimate(s), " << admissibility_shrinks
      << " step(s) shrunk to keep the dentin inside the enamel, " << clamped_steps
      << " step(s) at a physical step limit";
  return out.str();
}

bool FitSession::Run(bool* interrupted, std::string* error) {
  *interrupted = false;
  if (!options_.IsValid(error)) {
    *error = "invalid FitOptions:\n" + *error;
    return false;
  }
  start_ = std::chrono::steady_clock::now();
  const ProcessGroup& group = ProcessGroup::World();
  if (!group.RootsValue(!group.root() || MakeDirectories(options_.out_dir, error))) {
    if (!group.root()) *error = "rank 0 could not make " + options_.out_dir;
    return false;
  }
  if (options_.resume) {
    const std::string path = options_.out_dir + "/solver_state.json";
    auto read_state = [&] {
      if (!ReadSolverState(path, &state_, error)) return false;
      if (state_.optimizer != OptimizerName(options_.optimizer)) {
        *error = path + ": optimizer: the run to resume used '" + state_.optimizer +
                 "', not --optimizer=" + OptimizerName(options_.optimizer);
        return false;
      }
      if (static_cast<int>(state_.u.size()) != evaluator_->layout().size()) {
        *error = path + ": u has " + std::to_string(state_.u.size()) + " values; the scene has " +
                 std::to_string(evaluator_->layout().size()) + " parameters";
        return false;
      }
      return LoadConvergenceCsv(error);
    };
    // Every process reads the checkpoint (on a cluster, --out must be shared).
    if (!group.AllSucceeded(read_state(), error)) return false;
    seconds_at_start_ = state_.seconds;
    LOG(INFO) << "resuming " << path << " at iteration " << state_.iteration << ", stage "
              << state_.stage;
  }
  evaluator_->SetUnconstrained(state_.u.data());
  problem_ = std::make_unique<PhotoProblem>(evaluator_, training_, state_.u);

  for (int stage = state_.stage; stage < static_cast<int>(options_.schedule.size()); ++stage) {
    if (stage != state_.stage) {
      state_.stage = stage;
      state_.stage_iteration = 0;
      state_.adam = AdamState();
      state_.gauss_newton = GaussNewtonState();
    }
    LOG(INFO) << "stage " << stage + 1 << "/" << options_.schedule.size() << ": fitting "
              << options_.schedule[stage].groups.ToString() << " for "
              << options_.schedule[stage].iterations << " iterations ("
              << OptimizerName(options_.optimizer) << ")";
    bool ok = false;
    switch (options_.optimizer) {
      case Optimizer::kAdam:
        ok = RunAdamStage(stage, interrupted, error);
        break;
      case Optimizer::kGaussNewton:
        ok = RunGaussNewtonStage(stage, interrupted, error);
        break;
      case Optimizer::kLbfgs:
      case Optimizer::kNcg:
      case Optimizer::kBfgs:
        ok = RunLineSearchStage(stage, interrupted, error);
        break;
    }
    if (!ok) return false;
    if (*interrupted) return Checkpoint(error);
  }
  // The final point, logged once.
  evaluator_->set_seed(base_seed_);
  evaluator_->SetUnconstrained(problem_->u().data());
  double loss = 0;
  for (const PhotoEvaluation& e : evaluator_->EvaluatePhotos(training_, false)) loss += e.loss;
  AppendRow(static_cast<int>(options_.schedule.size()) - 1, loss, HoldoutLoss(),
            evaluator_->Unconstrained());
  return Checkpoint(error);
}

double FitSession::BeginStochasticStep(int stage, int t, double* holdout_se) {
  // Fresh Monte Carlo seeds every iteration: the gradient noise averages out.
  evaluator_->SetUnconstrained(problem_->u().data());
  const bool evaluate_holdout = options_.holdout_every > 0 && t % options_.holdout_every == 0;
  const MonitoredLoss h = evaluate_holdout ? HoldoutLossWithError() : MonitoredLoss{kNaN, 0};
  const double holdout = h.loss;
  *holdout_se = h.standard_error;
  evaluator_->set_seed(base_seed_ + 1000003u * (stage + 1) + 2u * t + 1u);
  return holdout;
}

bool FitSession::StopDue() {
  StopReason local = StopReason::kNone;
  if (g_stop_requested.load()) {
    local = StopReason::kStopRequest;
  } else if (options_.max_seconds > 0 &&
             std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count() >=
                 options_.max_seconds) {
    local = StopReason::kTimeBudget;
  }
  // Every process stops at the same iteration: a stop request that reached one reaches all.
  const int agreed = ProcessGroup::World().MaxOverProcesses(static_cast<int>(local));
  if (agreed != 0) stop_reason_ = static_cast<StopReason>(agreed);
  return stop_reason_ != StopReason::kNone;
}

template <typename Iteration>
FitSession::StepRecord FitSession::RecordOf(const Iteration& it, int steps_done, int first,
                                            double holdout, std::string note) {
  StepRecord r;
  r.step = it.iteration;
  r.steps_done = steps_done;
  r.first = first;
  r.train = 2 * it.cost;
  // A reverted step's held-out loss belongs to the point it left, not to the logged one.
  r.holdout = it.reverted ? kNaN : holdout;
  r.skipped = it.skipped;
  r.note = std::move(note);
  return r;
}

FitSession::StepEnd FitSession::EndStochasticStep(int stage, const StepRecord& r, ProgressBar* bar,
                                                  std::string* error) {
  state_.stage_iteration = r.steps_done;
  // The parameters this step's loss was evaluated at (the Problem holds the stepped ones).
  AppendRow(stage, r.train, r.holdout, evaluator_->Unconstrained());
  ++state_.iteration;
  if (r.skipped) {
    LOG(WARNING) << "iteration " << r.step << ": non-finite loss or gradient; step skipped";
  }
  if (options_.progress) {
    char per_it[32];
    std::snprintf(per_it, sizeof(per_it), " %.2f s/it", bar->Elapsed() / (r.steps_done - r.first));
    bar->Update(r.steps_done,
                "loss " + FormatLoss(r.train) +
                    (std::isfinite(r.holdout) ? " held-out " + FormatLoss(r.holdout) : "") +
                    r.note + per_it);
  }
  // The evaluator follows the stepped parameters so that checkpoints write them.
  evaluator_->SetUnconstrained(problem_->u().data());
  const bool stop = StopDue();
  if (stop || state_.iteration % options_.checkpoint_every == 0) {
    if (!Checkpoint(error)) return StepEnd::kWriteFailed;
  }
  return stop ? StepEnd::kStop : StepEnd::kContinue;
}

bool FitSession::RunAdamStage(int stage, bool* interrupted, std::string* error) {
  const FitStage& fs = options_.schedule[stage];
  const std::vector<double*> free = problem_->SetFitGroups(fs.groups, false);
  AdamOptions adam = options_.adam;
  adam.max_iterations = fs.iterations;
  adam.seed = base_seed_ + 7919u * (stage + 1);
  adam.scale = LearningRateScales(free, fs.groups);
  adam.divergence = options_.divergence;
  AdamMinimizer minimizer(problem_->problem(), free, problem_->residuals(), adam);
  ProgressBar bar("stage " + std::to_string(stage + 1) + " adam", fs.iterations);
  const int first = state_.stage_iteration;  // a resumed stage starts part way
  double holdout = kNaN;
  StepEnd end = StepEnd::kContinue;
  double holdout_se = 0;
  minimizer.before_evaluation = [&](int t) {
    holdout = BeginStochasticStep(stage, t, &holdout_se);
  };
  minimizer.monitored_loss = [&] { return MonitoredLoss{holdout, holdout_se}; };
  minimizer.before_batch_evaluation = [&](const std::vector<ceres::ResidualBlockId>& batch) {
    problem_->SetNextEvaluation(batch);
  };
  minimizer.after_step = [&](const AdamIteration& it, const AdamState& s) {
    state_.adam = s;
    safeguards_.reverts += it.reverted;
    end = EndStochasticStep(
        stage,
        RecordOf(it, s.iteration, first, holdout, it.reverted ? " (diverged: back to best)" : ""),
        &bar, error);
    return end == StepEnd::kContinue;
  };
  state_.adam.iteration = state_.stage_iteration;
  const MinimizerSummary summary = minimizer.Minimize(&state_.adam);
  return EndStochasticStage(
      stage, summary, end, [&] { minimizer.ApplyAverage(state_.adam); }, interrupted);
}

bool FitSession::EndStochasticStage(int stage, const MinimizerSummary& summary, StepEnd end,
                                    const std::function<void()>& apply_average, bool* interrupted) {
  if (options_.progress) std::fputc('\n', stderr);
  LOG(INFO) << "stage " << stage + 1 << ": " << summary.message;
  if (end == StepEnd::kWriteFailed) return false;
  if (summary.termination == MinimizerTermination::kStoppedByCaller) {
    *interrupted = true;
    LOG(INFO) << "stage " << stage + 1 << " stopped: "
              << (stop_reason_ == StopReason::kTimeBudget ? "time budget spent" : "stop request");
    if (options_.average_on_stop) apply_average();
  }
  // A completed stage leaves the iterate average in the blocks: the evaluator follows.
  evaluator_->SetUnconstrained(problem_->u().data());
  return true;
}

Eigen::MatrixXd FitSession::GaussNewtonMatrix(int stage, const std::vector<int>& scalars) const {
  const auto start = std::chrono::steady_clock::now();
  RenderOptions render = evaluator_->options().render;
  render.spp = options_.hessian_spp;
  const InformationEstimate estimate = EstimateInformation(
      evaluator_->tracer(), training_, scalars, render, base_seed_ + 7001u * (stage + 1));
  // ρ_i = (1/M) Σ (C − Cref)², so ∇² ½ Σ ρ_i ≈ (1/M) Σ JᵀJ in the physical values; the
  // minimiser applies dx/du at each step (its chain hook, below).
  const int n = static_cast<int>(scalars.size());
  Eigen::MatrixXd h = estimate.information;
  int thresholded = 0;
  if (options_.hessian_threshold_sds > 0) {
    for (int a = 0; a < n; ++a) {
      for (int b = 0; b < n; ++b) {
        if (a == b || h(a, b) == 0) continue;
        const double sd = std::sqrt(std::max(estimate.element_null_variance(a, b), 0.0));
        if (std::abs(h(a, b)) < options_.hessian_threshold_sds * sd) {
          h(a, b) = 0;
          thresholded += a < b;
        }
      }
    }
  }
  std::ostringstream z, held;
  z.precision(3);
  std::vector<int> hold;
  for (int a = 0; a < n; ++a) {
    const double sd = std::sqrt(estimate.null_variance[a]);
    const double za = sd > 0 ? h(a, a) / sd : 0.0;
    z << " " << za;
    h(a, a) += options_.hessian_ridge_sds * sd;
    if (options_.hessian_hold_below_z > 0 && za < options_.hessian_hold_below_z) hold.push_back(a);
  }
  // A zero row and column is the minimiser's sign for a scalar it must hold.
  for (int a : hold) {
    h.row(a).setZero();
    h.col(a).setZero();
    held << " " << evaluator_->layout().name(scalars[a]);
  }
  h /= evaluator_->normaliser();
  LOG(INFO) << "Gauss-Newton matrix of " << n << " scalars from " << training_.size()
            << " photos x 2 Jacobians at " << render.spp << " spp in "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
            << " s; information z per scalar:" << z.str();
  if (options_.hessian_threshold_sds > 0) {
    LOG(INFO) << thresholded << " of " << n * (n - 1) / 2 << " off-diagonal element(s) within "
              << options_.hessian_threshold_sds << " noise SD(s) of zero set to zero";
  }
  if (!hold.empty()) {
    LOG(INFO) << hold.size() << " scalar(s) with z < " << options_.hessian_hold_below_z
              << " held:" << held.str();
  }
  return h;
}

bool FitSession::RunGaussNewtonStage(int stage, bool* interrupted, std::string* error) {
  const FitStage& fs = options_.schedule[stage];
  const std::vector<double*> free = problem_->SetFitGroups(fs.groups, false);
  // Active scalars: those of the free blocks that the groups fit (in the order of `free`).
  const std::vector<bool> mask = PhotoProblem::FreeMask(evaluator_->layout(), fs.groups);
  std::vector<bool> active;
  std::vector<int> scalars;
  for (const ParameterBlock* b : FreeBlocksInOrder(free)) {
    for (int i = 0; i < b->size; ++i) {
      active.push_back(mask[b->offset + i]);
      if (mask[b->offset + i]) scalars.push_back(b->offset + i);
    }
  }
  GaussNewtonOptions gn = options_.gauss_newton;
  gn.max_iterations = fs.iterations;
  gn.divergence = options_.divergence;
  GaussNewtonMinimizer minimizer(problem_->problem(), free, problem_->residuals(), active, gn);
  minimizer.compute_information = [&] {
    evaluator_->SetUnconstrained(problem_->u().data());
    return GaussNewtonMatrix(stage, scalars);
  };
  // The cost is ½ Σ ρ_i: its gradient's noise covariance is a quarter of Σ ∂ρ_i/∂u's.
  minimizer.gradient_covariance = [&] {
    return Eigen::MatrixXd(0.25 * evaluator_->GradientNoiseCovariance(training_, scalars));
  };
  minimizer.chain = [&] {
    const std::vector<double>& u = problem_->u();
    Eigen::VectorXd d(scalars.size());
    for (size_t a = 0; a < scalars.size(); ++a) {
      d[a] = PhysicalDerivative(evaluator_->layout().kind(scalars[a]), u[scalars[a]]);
    }
    return d;
  };
  // The dentin stays inside the enamel at every iterate (a step that would leave is shrunk).
  const DentinAdmissibility admissibility(evaluator_->scene(), evaluator_->layout());
  if (fs.groups.shape && !admissibility.empty()) {
    minimizer.admissible = [&] { return admissibility.Admissible(problem_->u()); };
    for (int i : scalars) {
      minimizer.constrained.push_back(evaluator_->layout().kind(i) == ParameterKind::kBlendWeight);
    }
  }
  // Steps limited in physical terms at the current point.
  std::vector<double> mm_per_unit(scalars.size());
  for (size_t a = 0; a < scalars.size(); ++a) {
    mm_per_unit[a] = admissibility.MillimetresPerUnitWeight(scalars[a]);
  }
  minimizer.max_step_per_scalar = [&] {
    const std::vector<double>& u = problem_->u();
    Eigen::VectorXd limit(scalars.size());
    for (size_t a = 0; a < scalars.size(); ++a) {
      limit[a] = MaxUnconstrainedStep(evaluator_->layout().kind(scalars[a]), u[scalars[a]],
                                      options_.step_limits, mm_per_unit[a]);
    }
    return limit;
  };
  // The step test: the candidate's training loss with this step's seeds against the current
  // point's (the batch losses its gradient evaluation left), summed over photos per pixel batch;
  // the batches' spread gives the standard error of the change.
  // Variance-free variant (SceneEvaluator::VarianceFreeBatchLoss); the current point's batches
  // are rendered once per point and seed.
  std::vector<double> cross_at;  // the point and seed cross_current belongs to
  uint64_t cross_seed = 0;
  std::array<double, kLossBatches> cross_current{};
  bool cross_current_finite = true;
  if (options_.step_test && options_.step_test_variance_free) {
    minimizer.candidate_loss_change = [&](double* change, double* se) {
      const std::vector<double> evaluated = evaluator_->Unconstrained();
      if (evaluated != cross_at || evaluator_->options().render.seed != cross_seed) {
        cross_current_finite = true;
        cross_current = evaluator_->VarianceFreeBatchLoss(training_, &cross_current_finite);
        cross_at = evaluated;
        cross_seed = evaluator_->options().render.seed;
      }
      evaluator_->SetUnconstrained(problem_->u().data());
      bool finite = cross_current_finite;
      const std::array<double, kLossBatches> candidate =
          evaluator_->VarianceFreeBatchLoss(training_, &finite);
      evaluator_->SetUnconstrained(evaluated.data());  // the logged row is the evaluated point
      std::array<double, kLossBatches> d{};
      double sum = 0;
      for (int b = 0; b < kLossBatches; ++b) {
        d[b] = candidate[b] - cross_current[b];
        sum += d[b];
      }
      *change = 0.5 * sum;  // costs are ½ ρ
      *se = 0.5 * BatchSumStandardError(d);
      return finite && std::isfinite(sum);
    };
  } else if (options_.step_test) {
    minimizer.candidate_loss_change = [&](double* change, double* se) {
      const std::vector<double> evaluated = evaluator_->Unconstrained();
      evaluator_->SetUnconstrained(problem_->u().data());
      const auto& current = problem_->last_batch_losses();
      std::array<double, kLossBatches> d{};
      bool finite = true;
      const std::vector<PhotoEvaluation> candidate = evaluator_->EvaluatePhotos(training_, false);
      for (size_t i = 0; i < training_.size(); ++i) {
        const PhotoEvaluation& e = candidate[i];
        finite = finite && std::isfinite(e.loss);
        for (int b = 0; b < kLossBatches; ++b) d[b] += e.batch_loss[b] - current[i][b];
      }
      evaluator_->SetUnconstrained(evaluated.data());  // the logged row is the evaluated point
      double sum = 0;
      for (double v : d) sum += v;
      *change = 0.5 * sum;  // costs are ½ ρ
      *se = 0.5 * BatchSumStandardError(d);
      return finite && std::isfinite(sum);
    };
  }
  ProgressBar bar("stage " + std::to_string(stage + 1) + " gauss_newton", fs.iterations);
  const int first = state_.stage_iteration;
  double holdout = kNaN;
  StepEnd end = StepEnd::kContinue;
  double holdout_se = 0;
  minimizer.before_evaluation = [&](int t) {
    holdout = BeginStochasticStep(stage, t, &holdout_se);
  };
  minimizer.monitored_loss = [&] { return MonitoredLoss{holdout, holdout_se}; };
  minimizer.after_step = [&](const GaussNewtonIteration& it, const GaussNewtonState& s) {
    state_.gauss_newton = s;
    safeguards_.rejected_steps += it.rejections;
    safeguards_.no_step_iterations += it.no_step;
    safeguards_.reverts += it.reverted;
    safeguards_.reestimates += it.reestimated;
    safeguards_.admissibility_shrinks += it.admissibility_halvings > 0;
    safeguards_.clamped_steps += it.clamped;
    char noisy[48] = "";
    if (it.shrunk_directions > 0) {
      LOG(INFO) << "Gauss-Newton iteration " << it.iteration << ": " << it.shrunk_directions
                << " eigendirection(s) with a gradient at noise level, not moved";
      std::snprintf(noisy, sizeof(noisy), " (%d direction(s) at noise level)",
                    it.shrunk_directions);
    }
    char step[192];
    std::snprintf(step, sizeof(step), " step %.3f%s%s%s%s%s", it.step_norm, noisy,
                  it.clamped ? " (limited)" : "",
                  it.admissibility_halvings > 0 ? " (shrunk: dentin)" : "",
                  it.no_step          ? " (rejected)"
                  : it.rejections > 0 ? " (shrunk: loss)"
                                      : "",
                  it.reverted ? " (diverged: back to best)" : "");
    end = EndStochasticStep(stage, RecordOf(it, s.iteration, first, holdout, step), &bar, error);
    return end == StepEnd::kContinue;
  };
  state_.gauss_newton.iteration = state_.stage_iteration;
  const MinimizerSummary summary = minimizer.Minimize(&state_.gauss_newton);
  LOG(INFO) << "stage " << stage + 1 << " safeguards so far: " << safeguards_.ToString();
  return EndStochasticStage(
      stage, summary, end, [&] { minimizer.ApplyAverage(state_.gauss_newton); }, interrupted);
}

namespace {

class LineSearchCallback : public ceres::IterationCallback {
 public:
  explicit LineSearchCallback(std::function<bool(const ceres::IterationSummary&)> f)
      : f_(std::move(f)) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    return f_(s) ? ceres::SOLVER_CONTINUE : ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }

 private:
  std::function<bool(const ceres::IterationSummary&)> f_;
};

}  // namespace

bool FitSession::RunLineSearchStage(int stage, bool* interrupted, std::string* error) {
  const FitStage& fs = options_.schedule[stage];
  problem_->SetFitGroups(fs.groups, true);
  // Seeds frozen: the Monte Carlo loss is a deterministic function of u.
  evaluator_->set_seed(base_seed_ + 1000003u * (stage + 1));
  ceres::Solver::Options so;
  so.minimizer_type = ceres::LINE_SEARCH;
  switch (options_.optimizer) {
    case Optimizer::kLbfgs:
      so.line_search_direction_type = ceres::LBFGS;
      break;
    case Optimizer::kBfgs:
      so.line_search_direction_type = ceres::BFGS;
      break;
    case Optimizer::kNcg:
      so.line_search_direction_type = ceres::NONLINEAR_CONJUGATE_GRADIENT;
      break;
    case Optimizer::kAdam:
    case Optimizer::kGaussNewton:
      LOG(FATAL) << "not a line search";
  }
  const int remaining = fs.iterations - state_.stage_iteration;
  so.max_num_iterations = std::max(0, remaining);
  so.num_threads = 1;  // the renderer parallelises each evaluation
  so.update_state_every_iteration = true;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.function_tolerance = 1e-10;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-12;
  ProgressBar bar("stage " + std::to_string(stage + 1) + " " + OptimizerName(options_.optimizer),
                  std::max(1, remaining));
  bool write_failed = false;
  const uint64_t frozen_seed = evaluator_->options().render.seed;
  LineSearchCallback callback([&](const ceres::IterationSummary& s) {
    if (s.iteration == 0 && state_.stage_iteration > 0) return true;  // resumed start point
    evaluator_->SetUnconstrained(problem_->u().data());
    const bool evaluate_holdout =
        options_.holdout_every > 0 && state_.iteration % options_.holdout_every == 0;
    const double holdout = evaluate_holdout ? HoldoutLoss() : kNaN;
    evaluator_->set_seed(frozen_seed);
    AppendRow(stage, 2 * s.cost, holdout, problem_->u());
    if (s.iteration > 0) {
      ++state_.iteration;
      ++state_.stage_iteration;
    }
    if (options_.progress) {
      bar.Update(std::min(s.iteration, remaining),
                 "loss " + FormatLoss(2 * s.cost) +
                     (std::isfinite(holdout) ? " held-out " + FormatLoss(holdout) : "") + " step " +
                     FormatLoss(s.step_size));
    }
    const bool stop = StopDue();
    if (stop || (s.iteration > 0 && state_.iteration % options_.checkpoint_every == 0)) {
      if (!Checkpoint(error)) {
        write_failed = true;
        return false;
      }
    }
    if (stop) {
      *interrupted = true;
      return false;
    }
    return true;
  });
  so.callbacks.push_back(&callback);
  ceres::Solver::Summary summary;
  if (remaining > 0) ceres::Solve(so, problem_->problem(), &summary);
  if (options_.progress) std::fputc('\n', stderr);
  evaluator_->SetUnconstrained(problem_->u().data());
  LOG(INFO) << "ceres: " << summary.BriefReport();
  return !write_failed;
}

}  // namespace ivory
