// ivory_solve: fits the appearance parameters of a capture to its photos.
#include <gflags/gflags.h>
#include <glog/logging.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "data/downsample.h"
#include "data/file_util.h"
#include "data/scene.h"
#include "data/scene_parameters.h"
#include "render/progress_bar.h"
#include "solver/convergence_plot.h"
#include "solver/distributed.h"
#include "solver/fit_report.h"
#include "solver/fit_session.h"
#include "solver/grid_search_init.h"
#include "solver/html_report.h"
#include "solver/parameter_covariance.h"
#include "solver/photo_problem.h"
#include "solver/scene_evaluator.h"
#include "solver/side_by_side.h"

DEFINE_string(scene, "", "Capture to fit (ivory.scene/1 with photos), e.g. capture/scene.json.");
DEFINE_string(out, "",
              "Output folder: fit.json, convergence.csv/.png, compare/*.png, report.html.");
DEFINE_string(optimizer, "gauss_newton",
              "gauss_newton (ours: stochastic gradients preconditioned by the photos' "
              "Gauss-Newton matrix, estimated once per stage), adam (ours, stochastic) or a "
              "Ceres line search: lbfgs, ncg, bfgs.");
DEFINE_int32(iterations, 60, "Iterations in all (split over the stages with --staged).");
DEFINE_int32(spp, 0,
             "Samples per pixel of the image pass (0: 32 for gauss_newton, whose steps are "
             "only as good as each gradient; 8 for the others).");
DEFINE_int32(gradient_spp, 0, "Samples per pixel of the gradient pass (0: --spp).");
DEFINE_uint64(seed, 0, "Base random seed (0: the scene's render.seed).");
DEFINE_int32(threads, 0,
             "Render threads per process (0: every core; under mpirun, the machine's cores "
             "divided by the processes on it). Results do not depend on it.");
DEFINE_int32(chunk_tiles, ivory::SceneEvaluatorOptions().chunk_tiles,
             "A photo of more than this many 16x16-pixel tiles is rendered in chunks of this "
             "many, which mpirun's processes share out (0: whole photos). The fit depends on it "
             "at the level of rounding only, and not on the process or thread count.");
DEFINE_int32(max_depth, -1, "Scattering vertices per path (-1: the scene's render.max_depth).");
DEFINE_string(holdout, "",
              "Photos left out of the fit and reported as held-out error: comma-separated "
              "camera:NAME, light:NAME or CAMERA:LIGHT items.");
DEFINE_bool(resume, false, "Continue the run in --out from its solver_state.json.");
DEFINE_string(dump_gradient, "",
              "With --iterations=0: write the loss and its gradient with respect to every "
              "physical parameter (nested like the scene file) to this JSON file, and exit.");
DEFINE_string(standard_errors, "",
              "With --iterations=0: estimate how well the fitted photos determine the --fit "
              "parameters at the scene's values (standard errors from the photos' Monte Carlo "
              "noise, see solver/parameter_covariance.h), write them to this JSON file, print a "
              "table, and exit.");
DEFINE_int32(photo_spp, 0,
             "--standard_errors: samples per pixel the photos were rendered with (0: the "
             "scene's render.spp).");
DEFINE_int32(jacobian_spp, ivory::ParameterCovarianceOptions().jacobian_spp,
             "--standard_errors: samples per pixel of each of the two independent Jacobian "
             "renders per photo (their noise decides which parameters count as identified: a "
             "parameter whose information z is below 3 may be identified at more spp).");
DEFINE_int32(downsample, 1, "Fit at 1/K resolution (box-filtered photos and masks).");
DEFINE_string(init, "literature",
              "Starting point: 'literature' (the scene's parameters) or 'grid' (paper §7 grid "
              "search of a homogeneous tooth).");
DEFINE_int32(grid_points, 50000, "Points of the --init=grid search.");
DEFINE_string(fit, "enamel,dentin,shape",
              "Parameter groups to fit: enamel, dentin (their extinction and albedo), shape "
              "(the dentin blend weights), surface (absorption), gums, diffuse (cavity albedo), "
              "phase (beta, g1, g2 of the fitted media; without it they stay at the scene's).");
DEFINE_bool(staged, false,
            "Paper Fig. 9 schedule: enamel only, then + dentin and shape, then + the rest of "
            "--fit (surface, gums, diffuse, phase); --iterations split evenly.");
DEFINE_double(learning_rate, 0.05, "Adam step size in the unconstrained variables.");
DEFINE_double(lr_decay, ivory::AdamOptions().decay,
              "Adam learning-rate decay per iteration (1: constant).");
DEFINE_double(average_tail, 0.5,
              "Adam and gauss_newton: average the iterates of this last fraction of each stage "
              "and return the average (Polyak averaging; the Monte Carlo gradient noise scatters "
              "single iterates). 0: return the last iterate.");
DEFINE_double(gn_step, 0.5,
              "gauss_newton: fraction of the Gauss-Newton step taken per iteration (smaller: "
              "less scatter of the iterates, slower approach).");
DEFINE_double(gn_max_step, 1.0,
              "gauss_newton: largest change of any unconstrained variable in one step (larger "
              "components are clipped to it).");
DEFINE_double(gn_hold_below_z, 0,
              "gauss_newton: hold the scalars whose information z in the matrix estimate (its "
              "diagonal over its own noise SD, logged) is below this: the photos do not tell "
              "them from the renders' noise. 0: off.");
DEFINE_double(gn_matrix_threshold_sds, 0,
              "gauss_newton: set to zero the off-diagonal elements of the matrix estimate within "
              "this many of their own noise SDs of zero (a noisy coupling to a scalar the photos "
              "barely see turns another scalar's step into a large random one). 0: off.");
DEFINE_bool(gn_shrink_noisy_directions, false,
            "gauss_newton: shrink each eigendirection of the step by its gradient's "
            "signal-to-noise, max(0, 1 - noise variance / projection^2), the noise from the "
            "spread of the gradient's render tiles: a direction whose gradient is at noise level "
            "(the extinctions under frontal lights) does not move.");
DEFINE_int32(hessian_spp, 64,
             "gauss_newton: samples per pixel of each of the two Jacobian renders per training "
             "photo that estimate the Gauss-Newton matrix at the start of each stage.");
DEFINE_bool(gn_step_test, true,
            "gauss_newton: take a step only when the training loss at the candidate, rendered "
            "with the step's own seeds (common random numbers), did not rise beyond its standard "
            "error; otherwise halve it (up to 3 times) and shrink later steps (a trust region).");
DEFINE_bool(gn_step_test_variance_free, false,
            "gauss_newton: the step test's loss without the render's own variance (which grows "
            "with sigma_t and the albedo and can make a step toward the truth look like a rise): "
            "each point rendered twice at half --spp with independent seeds, loss (C1 - K)(C2 - "
            "K). About one image pass more per iteration.");
DEFINE_double(max_sigma_t_change, ivory::PhysicalStepLimits().sigma_t_relative,
              "gauss_newton: largest relative change of an extinction sigma_t in one step.");
DEFINE_double(max_one_minus_albedo_change, ivory::PhysicalStepLimits().one_minus_albedo_relative,
              "gauss_newton: largest relative change of 1 - albedo in one step.");
DEFINE_double(max_surface_mm, ivory::PhysicalStepLimits().surface_mm,
              "gauss_newton: largest motion of a dentin vertex in one step, mm.");
DEFINE_int32(divergence_patience, ivory::DivergenceOptions().patience,
             "When the held-out loss has not improved on its best for this many evaluations and "
             "their mean is --divergence_margin above it (and a standard error), go back to the "
             "best iterate and halve the steps (0: off; needs --holdout).");
DEFINE_double(divergence_margin, ivory::DivergenceOptions().margin,
              "Relative rise of the held-out loss over its best that counts as divergence.");
DEFINE_int32(minibatch, 0, "Adam: photos per step (0: all training photos).");
DEFINE_int32(checkpoint_every, 5, "Write fit.json and solver_state.json every N iterations.");
DEFINE_int32(holdout_every, 1, "Evaluate the held-out photos every N iterations.");
DEFINE_bool(compare, true, "Write compare/CAMERA_LIGHT.png (photo | fit | difference).");
DEFINE_int32(compare_upscale, 0, "Upscale of the comparison images (0: automatic).");
DEFINE_int32(compare_spp, 64, "Samples per pixel of the comparison renders.");
DEFINE_bool(progress, true, "Progress bar on stderr.");
DEFINE_bool(report, true,
            "Write OUT/report.html after a completed solve: the run, every photo's comparison "
            "image (fitted or held out), the convergence plot and the parameter table.");
DEFINE_bool(report_standard_errors, false,
            "With --report: estimate the standard errors of the free parameters at the fitted "
            "values from the fitted photos (as --standard_errors does; costs about two "
            "--jacobian_spp Jacobian renders per fitted photo), put them in the report and "
            "write OUT/standard_errors.json.");

namespace ivory {
namespace {

constexpr int kExitBadInput = 2;
constexpr int kExitInterrupted = 130;

// For the report: argv as given (before gflags removes the flags) and when the process started.
std::vector<std::string> g_command_line;
std::time_t g_start_time = 0;

// Under mpirun every process meets the same bad input and exits with the same code; the
// first one says why.
int Fail(int code, const std::string& message) {
  if (ProcessGroup::World().root()) std::fprintf(stderr, "ivory_solve: %s\n", message.c_str());
  return code;
}

// Every process holds the same results: `write` runs on the first one only. False on every
// process when it failed there.
bool RootWrites(const std::function<bool(std::string*)>& write, std::string* error) {
  const ProcessGroup& group = ProcessGroup::World();
  if (group.RootsValue(!group.root() || write(error))) return true;
  if (!group.root()) *error = "rank 0 could not write its output";
  return false;
}

bool ParseHoldout(const Scene& scene, const std::string& spec, std::vector<bool>* held,
                  std::string* error) {
  held->assign(scene.images.size(), false);
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    const size_t colon = item.find(':');
    if (colon == std::string::npos) {
      *error = "--holdout: '" + item + "' is not camera:NAME, light:NAME or CAMERA:LIGHT";
      return false;
    }
    const std::string a = item.substr(0, colon), b = item.substr(colon + 1);
    bool matched = false;
    for (size_t i = 0; i < scene.images.size(); ++i) {
      const Photo& p = scene.images[i];
      const bool hit = (a == "camera" && p.camera == b) || (a == "light" && p.light == b) ||
                       (p.camera == a && p.light == b);
      if (hit) (*held)[i] = matched = true;
    }
    if (!matched) {
      *error = "--holdout: '" + item + "' matches no photo of the scene";
      return false;
    }
  }
  return true;
}

int DumpGradient(SceneEvaluator* evaluator, const Scene& scene) {
  const ParameterLayout& layout = evaluator->layout();
  double loss = 0;
  std::vector<double> gradient(layout.size(), 0.0);
  std::vector<int> photos(evaluator->num_photos());
  for (int i = 0; i < evaluator->num_photos(); ++i) photos[i] = i;
  for (const PhotoEvaluation& e : evaluator->EvaluatePhotos(photos, true)) {
    loss += e.loss;
    for (int k = 0; k < layout.size(); ++k) gradient[k] += e.gradient_physical[k];
  }
  nlohmann::json out;
  out["loss"] = loss;
  out["gradient"] = NestedParameterJson(scene, layout, gradient);
  std::string error;
  if (!RootWrites(
          [&](std::string* e) {
            return WriteFileAtomic(FLAGS_dump_gradient, out.dump(2) + "\n", e);
          },
          &error)) {
    return Fail(1, error);
  }
  std::printf("loss %.10g; gradient written to %s\n", loss, FLAGS_dump_gradient.c_str());
  return 0;
}

// --standard_errors and --report_standard_errors: the estimate's settings from the flags.
ParameterCovarianceOptions CovarianceOptions(const Scene& working) {
  ParameterCovarianceOptions options;
  options.photo_spp = FLAGS_photo_spp > 0 ? FLAGS_photo_spp : working.render.spp;
  options.downsample = FLAGS_downsample;
  options.jacobian_spp = FLAGS_jacobian_spp;
  options.max_depth = FLAGS_max_depth;
  options.threads = FLAGS_threads;
  options.seed = FLAGS_seed;
  return options;
}

// The standard-errors file: one entry per free parameter, and how the estimate was made.
nlohmann::json StandardErrorsJson(const ParameterCovariance& cov,
                                  const ParameterCovarianceOptions& options, size_t photos) {
  nlohmann::json out = nlohmann::json::array();
  for (size_t i = 0; i < cov.parameters.size(); ++i) {
    out.push_back({{"parameter", cov.names[i]},
                   {"value", cov.values[i]},
                   {"standard_error", cov.standard_error[i]},
                   {"relative_error", cov.relative_error[i]},
                   {"most_correlated", cov.names[cov.most_correlated[i]]},
                   {"correlation", cov.correlation[i]},
                   {"identified", bool(cov.identified[i])},
                   {"information_z", cov.information_z[i]}});
  }
  return {{"photos", photos},
          {"photo_spp", options.photo_spp},
          {"downsample", options.downsample},
          {"jacobian_spp", options.jacobian_spp},
          {"seconds", cov.seconds},
          {"parameters", out}};
}

int StandardErrors(const Scene& working, const std::vector<int>& training,
                   const FitGroups& groups) {
  const ParameterCovarianceOptions options = CovarianceOptions(working);
  const std::vector<bool> free = PhotoProblem::FreeMask(LayoutOf(working), groups);
  ParameterCovariance cov;
  std::string error;
  if (!EstimateParameterCovariance(working, training, free, options, &cov, &error)) {
    return Fail(1, error);
  }
  std::printf("%-36s %12s %12s %9s  strongest correlation\n", "parameter", "value", "std. error",
              "relative");
  for (size_t i = 0; i < cov.parameters.size(); ++i) {
    std::printf("%-36s %12.5g %12.4g %9.4f  %+.2f %s (information z %.1f)\n", cov.names[i].c_str(),
                cov.values[i], cov.standard_error[i], cov.relative_error[i], cov.correlation[i],
                cov.names[cov.most_correlated[i]].c_str(), cov.information_z[i]);
  }
  const nlohmann::json doc = StandardErrorsJson(cov, options, training.size());
  if (!RootWrites(
          [&](std::string* e) {
            return WriteFileAtomic(FLAGS_standard_errors, doc.dump(2) + "\n", e);
          },
          &error)) {
    return Fail(1, error);
  }
  std::printf("standard errors of %zu parameters from %zu photos (%.1f s) written to %s\n",
              cov.parameters.size(), training.size(), cov.seconds, FLAGS_standard_errors.c_str());
  return 0;
}

// "2026-12-16 20:30:05 UTC", the process's start.
std::string FormatStartTime() {
  std::tm utc{};
  gmtime_r(&g_start_time, &utc);
  char buf[40];
  std::strftime(buf, sizeof(buf), "%Y-%m-%d %H:%M:%S UTC", &utc);
  return buf;
}

// "convergence.svg" when OUT holds one written since this process started (a plot writer that
// makes it beside the PNG), "" otherwise: an SVG left by an earlier run would show stale data.
std::string ConvergenceSvgOfThisRun() {
  const std::string path = FLAGS_out + "/convergence.svg";
  struct stat st;
  if (stat(path.c_str(), &st) != 0 || st.st_mtime < g_start_time) return "";
  return "convergence.svg";
}

// --report_standard_errors: the standard errors at the fitted values of `fitted` (the working
// scene at the final parameters) into inputs->standard_error, and OUT/standard_errors.json. An
// estimate that fails does not fail the solve: the report's note says why there are none. False
// only when the file cannot be written.
bool ReportStandardErrors(const Scene& fitted, const std::vector<int>& training,
                          const std::vector<bool>& free, HtmlReportInputs* inputs,
                          std::string* error) {
  const ParameterCovarianceOptions options = CovarianceOptions(fitted);
  ParameterCovariance cov;
  std::string why;
  if (!EstimateParameterCovariance(fitted, training, free, options, &cov, &why)) {
    LOG(WARNING) << "--report_standard_errors: " << why;
    inputs->standard_error_note = "the estimate failed: " + why;
    return true;
  }
  inputs->standard_error.assign(inputs->layout->size(), std::nan(""));
  for (size_t k = 0; k < cov.parameters.size(); ++k) {
    inputs->standard_error[cov.parameters[k]] = cov.standard_error[k];
  }
  char note[320];
  std::snprintf(note, sizeof(note),
                "at the fitted values, from the Monte Carlo noise of the %zu fitted photos "
                "(photo spp %d, two Jacobian renders of %d spp per photo, %.1f s; "
                "solver/parameter_covariance.h). Identification and correlations: "
                "standard_errors.json.",
                training.size(), options.photo_spp, options.jacobian_spp, cov.seconds);
  inputs->standard_error_note = note;
  const nlohmann::json doc = StandardErrorsJson(cov, options, training.size());
  return RootWrites(
      [&](std::string* e) {
        return WriteFileAtomic(FLAGS_out + "/standard_errors.json", doc.dump(2) + "\n", e);
      },
      error);
}

int Main() {
  if (FLAGS_scene.empty()) return Fail(kExitBadInput, "--scene is required (see --help)");
  const bool dump = !FLAGS_dump_gradient.empty();
  if (dump && FLAGS_iterations != 0) {
    return Fail(kExitBadInput, "--dump_gradient needs --iterations=0");
  }
  const bool standard_errors = !FLAGS_standard_errors.empty();
  if (standard_errors && (FLAGS_iterations != 0 || dump)) {
    return Fail(kExitBadInput, "--standard_errors needs --iterations=0 and no --dump_gradient");
  }
  if (FLAGS_report_standard_errors && (!FLAGS_report || dump || standard_errors)) {
    return Fail(kExitBadInput, "--report_standard_errors needs --report and a solve");
  }
  if (!dump && !standard_errors && FLAGS_out.empty())
    return Fail(kExitBadInput, "--out is required (see --help)");
  if (FLAGS_chunk_tiles < 0) {
    return Fail(kExitBadInput, "--chunk_tiles=" + std::to_string(FLAGS_chunk_tiles) +
                                   ": expected 0 (whole photos) or a tile count");
  }
  std::string error;
  Optimizer optimizer;
  if (!ParseOptimizer(FLAGS_optimizer, &optimizer, &error)) {
    return Fail(kExitBadInput, "--optimizer=" + FLAGS_optimizer + ": " + error);
  }
  if (FLAGS_init != "literature" && FLAGS_init != "grid") {
    return Fail(kExitBadInput, "--init=" + FLAGS_init + ": expected literature or grid");
  }
  // One line per violated condition, each naming its flag and value.
  const struct {
    bool bad;
    const char* need;
    double value;
  } ranges[] = {
      {FLAGS_iterations < 0, "--iterations >= 0", double(FLAGS_iterations)},
      {FLAGS_spp < 0, "--spp >= 0", double(FLAGS_spp)},
      {FLAGS_gradient_spp < 0, "--gradient_spp >= 0", double(FLAGS_gradient_spp)},
      {FLAGS_downsample < 1, "--downsample >= 1", double(FLAGS_downsample)},
      {FLAGS_jacobian_spp < 1, "--jacobian_spp >= 1", double(FLAGS_jacobian_spp)},
      {FLAGS_checkpoint_every < 1, "--checkpoint_every >= 1", double(FLAGS_checkpoint_every)},
      {FLAGS_holdout_every < 0, "--holdout_every >= 0", double(FLAGS_holdout_every)},
      {FLAGS_minibatch < 0, "--minibatch >= 0", double(FLAGS_minibatch)},
      {!(FLAGS_learning_rate > 0), "--learning_rate > 0", FLAGS_learning_rate},
      {!(FLAGS_lr_decay > 0 && FLAGS_lr_decay <= 1), "0 < --lr_decay <= 1", FLAGS_lr_decay},
      {!(FLAGS_average_tail >= 0 && FLAGS_average_tail <= 1), "0 <= --average_tail <= 1",
       FLAGS_average_tail},
      {!(FLAGS_gn_step > 0 && FLAGS_gn_step <= 1), "0 < --gn_step <= 1", FLAGS_gn_step},
      {!(FLAGS_gn_max_step > 0), "--gn_max_step > 0", FLAGS_gn_max_step},
      {!(FLAGS_gn_hold_below_z >= 0), "--gn_hold_below_z >= 0", FLAGS_gn_hold_below_z},
      {!(FLAGS_gn_matrix_threshold_sds >= 0), "--gn_matrix_threshold_sds >= 0",
       FLAGS_gn_matrix_threshold_sds},
      {FLAGS_hessian_spp < 1, "--hessian_spp >= 1", double(FLAGS_hessian_spp)},
      {!(FLAGS_max_sigma_t_change > 0), "--max_sigma_t_change > 0", FLAGS_max_sigma_t_change},
      {!(FLAGS_max_one_minus_albedo_change > 0), "--max_one_minus_albedo_change > 0",
       FLAGS_max_one_minus_albedo_change},
      {!(FLAGS_max_surface_mm > 0), "--max_surface_mm > 0", FLAGS_max_surface_mm},
      {FLAGS_divergence_patience < 0, "--divergence_patience >= 0",
       double(FLAGS_divergence_patience)},
  };
  std::string out_of_range;
  for (const auto& r : ranges) {
    if (!r.bad) continue;
    std::ostringstream line;
    line << (out_of_range.empty() ? "" : "\n") << "out of range: need " << r.need << " (is "
         << r.value << ")";
    out_of_range += line.str();
  }
  if (!out_of_range.empty()) return Fail(kExitBadInput, out_of_range);
  FitGroups groups;
  if (!FitGroups::Parse(FLAGS_fit, &groups, &error)) return Fail(kExitBadInput, error);

  Scene scene;
  const bool loaded = LoadScene(FLAGS_scene, SceneLoadOptions(), &scene, &error);
  if (!ProcessGroup::World().AllSucceeded(loaded, &error)) return Fail(kExitBadInput, error);
  if (scene.images.empty()) return Fail(kExitBadInput, FLAGS_scene + ": images: no photos to fit");
  for (const Photo& p : scene.images) {
    if (p.image.pixels.empty()) {
      return Fail(kExitBadInput, FLAGS_scene + ": images: photo '" + p.file + "' has no file");
    }
  }
  std::vector<bool> held;
  if (!ParseHoldout(scene, FLAGS_holdout, &held, &error)) return Fail(kExitBadInput, error);

  Scene working;
  if (!DownsampleScene(scene, FLAGS_downsample, &working, &error)) {
    return Fail(kExitBadInput, "--downsample=" + std::to_string(FLAGS_downsample) + ": " + error);
  }
  std::vector<int> training, holdout;
  for (size_t i = 0; i < held.size(); ++i) (held[i] ? holdout : training).push_back(i);
  if (training.empty() && !dump) return Fail(kExitBadInput, "--holdout leaves no photo to fit");
  if (standard_errors) return StandardErrors(working, training, groups);
  if (FLAGS_init == "grid" && !FLAGS_resume) {
    GridSearchOptions grid;
    grid.total_points = FLAGS_grid_points;
    grid.threads = FLAGS_threads;
    std::unique_ptr<ProgressBar> bar;
    grid.progress = [&](int done, int total) {
      if (!FLAGS_progress) return;
      if (!bar) bar = std::make_unique<ProgressBar>("grid search", total);
      bar->Update(done);
    };
    GridSearchResult result;
    if (!GridSearchInitialization(working, grid, &result, &error)) return Fail(1, error);
    ApplyGridSearchResult(result, &working);
    ApplyGridSearchResult(result, &scene);
    LOG(INFO) << "grid search (" << result.points << " points, " << result.seconds << " s): albedo "
              << result.albedo.transpose() << ", sigma_t " << result.sigma_t.transpose() << ", g "
              << result.g.transpose();
  }

  const int spp = FLAGS_spp > 0 ? FLAGS_spp : (optimizer == Optimizer::kGaussNewton ? 32 : 8);
  SceneEvaluatorOptions eopts;
  eopts.render.spp = spp;
  eopts.render.seed = FLAGS_seed;
  eopts.render.threads = FLAGS_threads;
  eopts.render.max_depth = FLAGS_max_depth;
  eopts.gradient_spp = FLAGS_gradient_spp;
  eopts.chunk_tiles = FLAGS_chunk_tiles;
  SceneEvaluator evaluator(working, eopts);
  if (dump) return DumpGradient(&evaluator, scene);

  FitOptions fopts;
  fopts.optimizer = optimizer;
  fopts.schedule = FLAGS_staged ? PaperSchedule(groups, FLAGS_iterations)
                                : std::vector<FitStage>{{groups, FLAGS_iterations}};
  fopts.adam.learning_rate = FLAGS_learning_rate;
  fopts.adam.decay = FLAGS_lr_decay;
  fopts.adam.average_tail = FLAGS_average_tail;
  fopts.adam.minibatch = FLAGS_minibatch;
  fopts.gauss_newton.step_fraction = FLAGS_gn_step;
  fopts.gauss_newton.max_step = FLAGS_gn_max_step;
  fopts.gauss_newton.average_tail = FLAGS_average_tail;
  fopts.gauss_newton.shrink_noisy_directions = FLAGS_gn_shrink_noisy_directions;
  fopts.hessian_spp = FLAGS_hessian_spp;
  fopts.hessian_hold_below_z = FLAGS_gn_hold_below_z;
  fopts.hessian_threshold_sds = FLAGS_gn_matrix_threshold_sds;
  fopts.step_test = FLAGS_gn_step_test;
  fopts.step_test_variance_free = FLAGS_gn_step_test_variance_free;
  fopts.step_limits.sigma_t_relative = FLAGS_max_sigma_t_change;
  fopts.step_limits.one_minus_albedo_relative = FLAGS_max_one_minus_albedo_change;
  fopts.step_limits.surface_mm = FLAGS_max_surface_mm;
  fopts.divergence.patience = FLAGS_divergence_patience;
  fopts.divergence.margin = FLAGS_divergence_margin;
  fopts.checkpoint_every = FLAGS_checkpoint_every;
  fopts.holdout_every = FLAGS_holdout_every;
  fopts.out_dir = FLAGS_out;
  fopts.resume = FLAGS_resume;
  fopts.progress = FLAGS_progress;
  if (!fopts.IsValid(&error)) return Fail(kExitBadInput, error);
  LOG(INFO) << FLAGS_scene << ": " << training.size() << " photos fitted, " << holdout.size()
            << " held out, " << working.cameras[0].width << "x" << working.cameras[0].height
            << " px (1/" << FLAGS_downsample << "), " << evaluator.layout().size() << " parameters";

  InstallStopHandlers();
  FitSession session(scene, &evaluator, training, holdout, fopts);
  bool interrupted = false;
  if (!session.Run(&interrupted, &error)) return Fail(1, error);
  const ProcessGroup& group = ProcessGroup::World();
  if (group.size() > 1 && !session.rows().empty()) {
    // What the first process received from the others (bench/mpi_scaling.sh reads this line).
    const int iterations = std::max(1, session.rows().back().iteration);
    LOG(INFO) << "distributed solve: received " << 8.0 * group.doubles_received() / iterations
              << " bytes per iteration (" << evaluator.layout().size() << " parameters, "
              << iterations << " iterations, " << group.size() << " processes)";
  }
  if (interrupted) {
    if (ProcessGroup::World().root())
      std::fprintf(stderr,
                   "ivory_solve: stopped; %s/fit.json and solver_state.json hold the last "
                   "iterate (continue with --resume)\n",
                   FLAGS_out.c_str());
    return kExitInterrupted;
  }

  // ---- What a person looks at.
  ConvergenceSeries series;
  series.label = OptimizerName(optimizer);
  for (const ConvergenceRow& r : session.rows()) {
    series.iteration.push_back(r.iteration);
    series.seconds.push_back(r.seconds);
    series.train_loss.push_back(r.train_loss);
    series.holdout_loss.push_back(r.holdout_loss);
  }
  if (!RootWrites(
          [&](std::string* e) {
            return WriteConvergencePlot(FLAGS_out + "/convergence.png", {series}, e) &&
                   WriteConvergencePlotSvg(FLAGS_out + "/convergence.svg", {series}, e);
          },
          &error)) {
    return Fail(1, error);
  }
  HtmlReportInputs report;
  const int compare_spp = std::max(FLAGS_compare_spp, spp);
  for (int i = 0; i < evaluator.num_photos(); ++i) {
    const Photo& p = evaluator.scene().images[i];
    ReportPhoto photo;
    photo.camera = p.camera;
    photo.light = p.light;
    photo.held_out = held[i];
    report.photos.push_back(photo);
  }
  if (FLAGS_compare) {
    if (!RootWrites([&](std::string* e) { return MakeDirectories(FLAGS_out + "/compare", e); },
                    &error)) {
      return Fail(1, error);
    }
    // The comparison renders use more samples than the fit, so that what differs is the fit.
    evaluator.set_spp(compare_spp);
    const int width = working.cameras[0].width;
    const int upscale =
        FLAGS_compare_upscale > 0 ? FLAGS_compare_upscale : std::max(1, 256 / std::max(1, width));
    std::vector<int> photos(evaluator.num_photos());
    for (int i = 0; i < evaluator.num_photos(); ++i) photos[i] = i;
    const std::vector<PhotoEvaluation> renders = evaluator.EvaluatePhotos(photos, false, true);
    for (int i = 0; i < evaluator.num_photos(); ++i) {
      const Photo& p = evaluator.scene().images[i];
      const PhotoEvaluation& e = renders[i];
      const std::string name = "compare/" + p.camera + "_" + p.light + ".png";
      if (!RootWrites(
              [&](std::string* why) {
                return WriteSideBySide(FLAGS_out + "/" + name, p.image, e.rendered, p.mask, upscale,
                                       why);
              },
              &error)) {
        return Fail(1, error);
      }
      report.photos[i].image = name;
      // ρ_i is normalised by the training photos' count; per photo, by its own.
      report.photos[i].loss =
          e.loss * evaluator.normaliser() / std::max(1.0, evaluator.CountValid({i}));
    }
  }
  const ParameterLayout& layout = evaluator.layout();
  std::vector<double> truth;
  const std::string truth_path = (std::filesystem::path(scene.base_dir) / "truth.json").string();
  if (std::filesystem::exists(truth_path)) {
    Scene truth_scene;
    SceneLoadOptions lo;
    lo.load_photos = false;
    if (LoadScene(truth_path, lo, &truth_scene, &error) &&
        LayoutOf(truth_scene).size() == layout.size()) {
      truth = PackParameters(truth_scene, layout);
    }
  }
  const std::vector<bool> free = session.FreeMaskOfAllStages();
  std::printf("%s", FormatFitReport(layout, session.initial_physical(), session.final_physical(),
                                    truth.empty() ? nullptr : &truth, free)
                        .c_str());
  const ConvergenceRow& first = session.rows().front();
  const ConvergenceRow& last = session.rows().back();
  std::printf("training loss %.4e -> %.4e", first.train_loss, last.train_loss);
  if (std::isfinite(last.holdout_loss)) {
    std::printf("; held-out loss %.4e -> %.4e", first.holdout_loss, last.holdout_loss);
  }
  std::printf("; %d iterations in %.1f s\nsafeguards: %s\n", last.iteration, last.seconds,
              session.safeguards().ToString().c_str());
  std::string also;
  if (FLAGS_report) {
    report.command_line = g_command_line;
    report.start_time = FormatStartTime();
    report.scene_path = FLAGS_scene;
    report.optimizer = OptimizerName(optimizer);
    report.safeguards = session.safeguards().ToString();
    SetTimingsFromRows(session.rows(), &report);
    report.convergence_png = "convergence.png";
    report.convergence_svg = ConvergenceSvgOfThisRun();
    report.compare_spp = FLAGS_compare ? compare_spp : 0;
    report.layout = &layout;
    report.initial = session.initial_physical();
    report.final_values = session.final_physical();
    report.truth = truth;
    report.free = free;
    if (FLAGS_report_standard_errors) {
      if (!ReportStandardErrors(evaluator.scene(), training, free, &report, &error)) {
        return Fail(1, error);
      }
      if (!report.standard_error.empty()) also += ", standard_errors.json";
    } else {
      report.standard_error_note =
          "not computed: --report_standard_errors is off (the estimate costs about two "
          "--jacobian_spp Jacobian renders per fitted photo).";
    }
    if (!RootWrites(
            [&](std::string* e) { return WriteHtmlReport(FLAGS_out + "/report.html", report, e); },
            &error)) {
      return Fail(1, error);
    }
    also += ", report.html";
  }
  std::printf("wrote %s/fit.json, convergence.csv, convergence.png/.svg%s%s\n", FLAGS_out.c_str(),
              FLAGS_compare ? ", compare/*.png" : "", also.c_str());
  return 0;
}

}  // namespace
}  // namespace ivory

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "fits the appearance parameters of a capture to its photos.\n"
      "  ivory_solve --scene=capture/scene.json --out=fit [--optimizer=adam|gauss_newton|\n"
      "              lbfgs|ncg|bfgs] [--iterations=N] [--spp=N]\n"
      "              [--holdout=camera:right,light:L05] [--resume]\n"
      "  ivory_solve --scene=capture/scene.json --iterations=0 --dump_gradient=grad.json\n"
      "  mpirun -np N ivory_solve ...: the same flags and outputs (bit for bit), the photos'\n"
      "              renders shared out over N processes (README, Distributed solve)\n"
      "Writes OUT/fit.json (the scene with the fitted parameters), OUT/convergence.csv and .png,\n"
      "OUT/compare/*.png, OUT/report.html (the run, photos, plot and parameters in one page; "
      "--report)\n"
      "and a table of initial / final (/ true) parameters on stdout.");
  ivory::g_start_time = std::time(nullptr);
  ivory::g_command_line.assign(argv, argv + argc);
  const ivory::MpiSession mpi(&argc, &argv);
  const ivory::ProcessGroup& group = ivory::ProcessGroup::World();
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  FLAGS_logtostderr = true;
  if (!group.root()) {
    // Every process computes the same things; the first one reports them. The others keep
    // stderr for errors and crashes.
    FLAGS_progress = false;
    FLAGS_minloglevel = google::GLOG_ERROR;
    if (!std::freopen("/dev/null", "w", stdout)) std::perror("ivory_solve: /dev/null");
  }
  if (FLAGS_threads == 0 && group.local_size() > 1) {
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    FLAGS_threads = std::max(1, cores / group.local_size());
  }
  google::InitGoogleLogging(argv[0]);
  if (group.size() > 1) {
    LOG(INFO) << "distributed solve: " << group.size() << " processes (" << group.local_size()
              << " on this machine, " << FLAGS_threads << " render threads each)";
  }
  return ivory::Main();
}
