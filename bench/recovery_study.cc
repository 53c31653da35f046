// recovery_study: the recovery study of issue 6. Renders synthetic captures with known truth,
// fits them with Adam, Gauss-Newton, L-BFGS and NCG at equal wall-clock budgets, and writes
// OUT/RESULTS.md (every figure from runs this program made, with the command line that made
// it), the convergence plots OUT/convergence_{literature,grid,jaw}.png and each run's solver
// outputs.
//
//   recovery_study --out=DIR [--quick] [--budget_seconds=S] [--threads=N]
//   recovery_study --evaluate=RUN_DIR,... --capture=DIR --out=DIR [--eval_spp=N]
//     the image errors of finished runs (their fit.json) against a capture the study wrote,
//     at more spp than the study's own table (its noise floor falls as 1/sqrt(spp)), and their
//     parameter errors and dentin surface distance against its truth.json.
//
// (a) one incisor: 3 cameras x 14 lights; lights 9..13 and the whole "right" camera are held
//     out; (b) the 14-tooth jaw (full mode only). Starts: the literature values and (full mode)
//     the grid search of paper §7. --quick shrinks everything so that the test can run it.
//
// This file holds the flags and the order of the study's stages; bench/study/ holds the runs
// (study_runs.h), the measures against the truth (study_evaluation.h) and the report
// (study_report.h), which take what they need as arguments, not from the flags.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "bench/study/study_evaluation.h"
#include "bench/study/study_report.h"
#include "bench/study/study_runs.h"
#include "bench/study/study_types.h"
#include "data/downsample.h"
#include "data/file_util.h"
#include "data/scene.h"
#include "data/scene_parameters.h"
#include "data/synthetic_capture.h"
#include "model/parameter_layout.h"
#include "solver/fit_report.h"
#include "solver/grid_search_init.h"
#include "solver/parameter_covariance.h"
#include "solver/photo_problem.h"

DEFINE_string(out, "", "Output folder: RESULTS.md, convergence_*.png, run folders.");
DEFINE_bool(quick, false,
            "Small study for the test: 32x24 px, 16 spp photos, 1 camera x 4 lights (one held "
            "out), short budgets, shortened ablation, no jaw, no grid start.");
DEFINE_double(budget_seconds, 0, "Wall-clock budget per optimiser run (0: 200 full, 25 quick).");
DEFINE_double(ablation_seconds, 0, "Budget per ablation run (0: 120 full, 8 quick).");
DEFINE_int32(photo_spp, 0, "Samples per pixel of the photos (0: 64 full, 16 quick).");
DEFINE_int32(fit_spp, 8,
             "Samples per pixel of the solver's image and gradient passes (Adam and the line "
             "searches; ivory_solve's default for them).");
DEFINE_int32(gn_spp, 32,
             "Samples per pixel of Gauss-Newton's image and gradient passes (ivory_solve's "
             "default: gauss_newton is its default optimizer).");
DEFINE_int32(hessian_spp, 0,
             "Gauss-Newton: spp of each of the two Jacobian renders per photo for its matrix "
             "(0: 64 full, as ivory_solve; 8 quick).");
DEFINE_int32(eval_spp, 0, "Samples per pixel of the final image-error renders (0: 16).");
DEFINE_int32(jaw_photo_spp, 32,
             "Samples per pixel of the jaw's photos (and 1/4 of it for its "
             "image-error renders).");
DEFINE_int32(downsample, 0, "Fit at 1/K of the photos' resolution (0: 2 full, 1 quick).");
DEFINE_int32(threads, 0, "Render threads (0: every core).");
DEFINE_int32(holdout_every, 0, "Held-out loss every N iterations (0: 5 full, 1 quick).");
DEFINE_bool(jaw, true, "Full mode: also run (b), the 14-tooth jaw.");
DEFINE_bool(grid_start, true, "Full mode: also start from --init=grid.");
DEFINE_string(optimizers, "adam,gauss_newton,lbfgs,ncg",
              "Comma-separated optimisers of the literature-start and jaw runs (the grid start "
              "runs those of adam, lbfgs, ncg listed here). A subset, e.g. gauss_newton alone at "
              "a longer --budget_seconds, studies one optimiser without the others' time.");
DEFINE_bool(ablation, true, "Run the Fig. 9 ablation (three Gauss-Newton runs).");
DEFINE_bool(phase_known_controls, true,
            "Run the control fits with the true phase functions given (those of Adam and "
            "Gauss-Newton that --optimizers lists).");
DEFINE_uint64(seed, 1, "Seed of the truth perturbation and the photos.");
DEFINE_string(evaluate, "",
              "Comma-separated run folders (each with a fit.json): skip the study and write "
              "OUT/EVALUATION.md, their image errors against --capture at --eval_spp and their "
              "parameter errors and dentin surface distance against its truth.json.");
DEFINE_string(capture, "",
              "--evaluate: a capture the study wrote (OUT/single/capture: scene.json, "
              "truth.json, photos/, masks/).");
DEFINE_int32(fitted_lights, 9, "--evaluate: lights 0..N-1 were fitted (the study's split).");

namespace ivory::study {
namespace {

// Every optimiser on the literature start and the jaw; the grid start (a second start point,
// for the three optimisers the issue names) leaves Gauss–Newton out to keep the study's length.
// --optimizers selects among them.
const std::vector<std::string> kOptimizers = {"adam", "gauss_newton", "lbfgs", "ncg"};
const std::vector<std::string> kGridOptimizers = {"adam", "lbfgs", "ncg"};

// The items of --optimizers, in its order (empty items dropped).
std::vector<std::string> ListedOptimizers() {
  std::vector<std::string> names;
  std::stringstream list(FLAGS_optimizers);
  for (std::string name; std::getline(list, name, ',');) {
    if (!name.empty()) names.push_back(name);
  }
  return names;
}

// The optimisers of `all` that --optimizers lists, in `all`'s order.
std::vector<std::string> Selected(const std::vector<std::string>& all) {
  const std::vector<std::string> names = ListedOptimizers();
  std::vector<std::string> out;
  for (const std::string& o : all) {
    if (std::find(names.begin(), names.end(), o) != names.end()) out.push_back(o);
  }
  return out;
}

// An error for a name in --optimizers that is not an optimiser, or for an empty list.
bool CheckOptimizersFlag(std::string* error) {
  const std::vector<std::string> names = ListedOptimizers();
  for (const std::string& name : names) {
    if (std::find(kOptimizers.begin(), kOptimizers.end(), name) == kOptimizers.end()) {
      *error = "--optimizers: unknown optimiser \"" + name + "\" (one of adam, gauss_newton, " +
               "lbfgs, ncg)";
      return false;
    }
  }
  if (names.empty()) *error = "--optimizers: empty list";
  return !names.empty();
}

int Fail(const std::string& message) {
  std::fprintf(stderr, "recovery_study: %s\n", message.c_str());
  return 1;
}

// The flags' settings, each 0 there resolved to its full or --quick default.
StudyConfig ConfigFromFlags() {
  StudyConfig cfg;
  cfg.quick = FLAGS_quick;
  cfg.photo_spp = FLAGS_photo_spp > 0 ? FLAGS_photo_spp : (cfg.quick ? 16 : 64);
  cfg.fit_spp = FLAGS_fit_spp;
  cfg.gn_spp = FLAGS_gn_spp;
  cfg.hessian_spp = FLAGS_hessian_spp > 0 ? FLAGS_hessian_spp : (cfg.quick ? 8 : 64);
  cfg.eval_spp = FLAGS_eval_spp > 0 ? FLAGS_eval_spp : 16;
  cfg.downsample = FLAGS_downsample > 0 ? FLAGS_downsample : (cfg.quick ? 1 : 2);
  cfg.holdout_every = FLAGS_holdout_every > 0 ? FLAGS_holdout_every : (cfg.quick ? 1 : 5);
  cfg.budget = FLAGS_budget_seconds > 0 ? FLAGS_budget_seconds : (cfg.quick ? 25 : 200);
  cfg.ablation_budget = FLAGS_ablation_seconds > 0 ? FLAGS_ablation_seconds : (cfg.quick ? 8 : 120);
  cfg.threads = FLAGS_threads;
  return cfg;
}

// --evaluate: the image errors of finished runs against a capture the study wrote.
int EvaluateRuns(const std::string& command, const StudyConfig& cfg, const std::string& out) {
  const auto start = std::chrono::steady_clock::now();
  if (FLAGS_capture.empty()) return Fail("--evaluate needs --capture=DIR");
  std::string error;
  Capture c;
  c.name = c.dir = FLAGS_capture;
  if (!LoadScene(FLAGS_capture + "/scene.json", SceneLoadOptions(), &c.scene, &error)) {
    return Fail(error);
  }
  SceneLoadOptions values_only;
  values_only.load_meshes = false;
  values_only.load_photos = false;
  const ParameterLayout layout = LayoutOf(c.scene);
  auto values_of = [&](const std::string& path, std::vector<double>* physical) {
    Scene s;
    if (!LoadScene(path, values_only, &s, &error)) return false;
    if (LayoutOf(s).size() != layout.size()) {
      error = path + ": its parameters do not match " + FLAGS_capture + "/scene.json";
      return false;
    }
    *physical = PackParameters(s, layout);
    return true;
  };
  if (!values_of(FLAGS_capture + "/truth.json", &c.truth_physical)) return Fail(error);
  SplitPhotos(FLAGS_fitted_lights, &c);
  if (c.training.empty() || c.holdout.empty()) {
    return Fail(FLAGS_capture + ": --fitted_lights=" + std::to_string(FLAGS_fitted_lights) +
                " leaves no fitted or no held-out photo");
  }
  std::vector<std::string> runs;
  std::stringstream list(FLAGS_evaluate);
  for (std::string item; std::getline(list, item, ',');) {
    if (!item.empty()) runs.push_back(item);
  }
  std::vector<std::vector<double>> values(runs.size());
  for (size_t i = 0; i < runs.size(); ++i) {  // every fit read before any render
    if (!values_of(runs[i] + "/fit.json", &values[i])) return Fail(error);
  }
  std::vector<std::pair<std::string, ImageErrors>> rows;
  rows.push_back({"truth", EvaluateImages(c, c.truth_physical, cfg, &c.truth_renders)});
  for (size_t i = 0; i < runs.size(); ++i) {
    rows.push_back({runs[i], EvaluateImages(c, values[i], cfg)});
    LOG(INFO) << runs[i] << ": held-out / fitted, vs truth render "
              << FormatModelRatio(rows.back().second);
  }
  // Parameter errors against the truth, over the scalars each run moved from the capture's
  // start (the evaluation does not know the run's --fit; a held group keeps its start value).
  const std::vector<double> initial = PackParameters(c.scene, layout);
  std::ostringstream params;
  params << "\nParameter errors against truth.json, median per group over the scalars the run "
            "moved from scene.json's start (relative; dentin weights absolute); dentin surface "
            "distance: mean over the dentin vertices of the distance between the run's and the "
            "truth's blend shapes, in mm, and as a fraction of the start's.\n\n"
            "| run | enamel σt | enamel α | dentin σt | dentin α | surface absorption | "
            "dentin weights | dentin surface distance, mm |\n|---|---|---|---|---|---|---|---|\n";
  const double start_distance = DentinSurfaceDistance(c.scene, layout, initial, c.truth_physical);
  for (size_t i = 0; i < runs.size(); ++i) {
    std::vector<bool> moved(layout.size());
    for (size_t k = 0; k < moved.size(); ++k) moved[k] = values[i][k] != initial[k];
    const auto start_error = MedianRelativeErrorByGroup(layout, initial, c.truth_physical, moved);
    const auto error = MedianRelativeErrorByGroup(layout, values[i], c.truth_physical, moved);
    params << "| " << runs[i] << " |";
    for (const char* g : {"enamel.sigma_t", "enamel.albedo", "dentin.sigma_t", "dentin.albedo",
                          "surface.absorption", "dentin_weights"}) {
      const auto a = start_error.find(g), b = error.find(g);
      if (b == error.end()) {
        params << " - |";
      } else {
        params << " " << Fmt("%.3f", a->second) << " -> " << Fmt("%.3f", b->second) << " |";
      }
    }
    const double d = DentinSurfaceDistance(c.scene, layout, values[i], c.truth_physical);
    params << " " << Fmt("%.4f", start_distance) << " -> " << Fmt("%.4f", d) << " ("
           << Fmt("%.2f", d / start_distance) << "x) |\n";
  }
  std::ostringstream md;
  md << "# Image errors of finished runs\n\nWritten by `recovery_study` on " << Now() << ":\n\n    "
     << command << "\n\nCapture `" << FLAGS_capture << "`: " << c.training.size()
     << " fitted photos (lights 0.." << FLAGS_fitted_lights - 1
     << ", cameras other than \"right\"), " << c.held_lights.size()
     << " held-out photos of further lights, " << c.held_camera.size()
     << " of the \"right\" camera; renders at " << cfg.eval_spp << " spp (two of "
     << std::max(1, cfg.eval_spp / 2)
     << " spp per run with the study's two seeds), full resolution, valid pixels. Columns as in "
        "RESULTS.md's image-error tables: the last three take the photos' and the renders' "
        "noise out (the error the parameters cause; 'floor': two standard errors of that "
        "estimate).\n\n"
     << ImageErrorTable(rows) << params.str() << "\nWall time: "
     << Fmt("%.1f", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count())
     << " s.\n";
  if (!MakeDirectories(out, &error) || !WriteFileAtomic(out + "/EVALUATION.md", md.str(), &error)) {
    return Fail(error);
  }
  std::printf("%s", md.str().c_str());
  return 0;
}

// What every section of RESULTS.md names, and the folder the study writes to.
struct Invocation {
  std::string command, date, out;
};

// The single incisor of (a), and what the sections after its optimiser runs reuse.
struct SingleIncisor {
  SyntheticCaptureOptions options;  // the frontal rig of the standard errors varies these
  int fitted_lights = 9;
  Capture capture;
  FitGroups groups;         // enamel, dentin, shape
  EvaluationTiming timing;  // at the literature start: it sizes every run on this capture
  ImageErrors truth_images;
  std::vector<RunResult> literature_runs;
};

// The capture of (a) with its truth's image errors (and renders, that the runs' are compared
// with).
bool MakeSingleIncisor(const StudyConfig& cfg, uint64_t seed, const std::string& out,
                       SingleIncisor* s, std::string* error) {
  SyntheticCaptureOptions& so = s->options;
  so.teeth = 1;
  so.seed = seed;
  so.spp = cfg.photo_spp;
  s->fitted_lights = 9;
  if (cfg.quick) {
    so.cameras = 1;
    so.lights = 4;
    so.width = 32;
    so.height = 24;
    so.tooth_rings = so.tooth_segments = 24;
    so.max_depth = 32;
    s->fitted_lights = 3;
  } else {
    so.cameras = 3;
    so.lights = 14;
    so.width = 128;
    so.height = 96;
  }
  // An extracted tooth can be lit from every side: lights on the whole sphere and no backdrop
  // (it would shadow the lights behind). Light that has crossed the tooth is what identifies
  // the extinctions; the Identifiability section compares the frontal rig of the jaw.
  so.full_sphere_lights = true;
  so.backdrop = false;
  Capture& single = s->capture;
  if (!MakeCapture("single incisor", so, s->fitted_lights, cfg, out + "/single/capture", &single,
                   error)) {
    return false;
  }
  // The truth has a surface absorption layer (synthetic_capture.h), so the study fits it too.
  s->groups.surface = true;
  s->truth_images = EvaluateImages(single, single.truth_physical, cfg, &single.truth_renders);
  return true;
}

// The grid search of paper §7 at the fitted resolution, applied to `start`.
bool GridStart(const StudyConfig& cfg, Scene* start, std::string* note, std::string* error) {
  Scene working;
  if (!DownsampleScene(*start, cfg.downsample, &working, error)) return false;
  GridSearchOptions go;
  go.threads = cfg.threads;
  GridSearchResult gr;
  if (!GridSearchInitialization(working, go, &gr, error)) return false;
  ApplyGridSearchResult(gr, start);
  *note = "Grid search: " + std::to_string(gr.points) + " points in " + Fmt("%.1f", gr.seconds) +
          " s (not part of the optimisers' budgets).";
  return true;
}

struct StartRuns {
  std::string start;
  std::vector<RunResult> runs;
};

// (a): the optimisers from the literature start and (full mode, --grid_start) the grid
// search's; each start's convergence plot and section.
bool SingleIncisorSection(const Invocation& inv, const StudyConfig& cfg, bool grid_start,
                          SingleIncisor* s, std::ostringstream* md, std::string* error) {
  const Capture& single = s->capture;
  std::vector<StartRuns> starts;
  std::vector<std::string> start_names = {"literature"};
  if (!cfg.quick && grid_start) start_names.push_back("grid");
  std::string grid_note;
  for (const std::string& start_name : start_names) {
    const std::vector<std::string> optimizers =
        Selected(start_name == "grid" ? kGridOptimizers : kOptimizers);
    if (optimizers.empty()) continue;  // the grid start when only gauss_newton is selected
    Scene start = single.scene;
    if (start_name == "grid") {
      if (!GridStart(cfg, &start, &grid_note, error)) return false;
    } else if (!TimeStartPoint(single, start, cfg, &s->timing, error)) {
      return false;
    }
    StartRuns sr;
    sr.start = start_name;
    if (!RunOptimizers(single, start, optimizers, s->groups, cfg.budget, s->timing, cfg,
                       inv.out + "/single/" + start_name + "_", &sr.runs, error)) {
      return false;
    }
    starts.push_back(std::move(sr));
  }
  for (const StartRuns& sr : starts) {
    const std::string plot = "convergence_" + sr.start + ".png";
    if (!WriteRunsPlot(inv.out + "/" + plot, sr.runs, error)) return false;
    *md << "## (a) Single incisor, " << sr.start << " start\n\n"
        << CommandLine(inv.command, inv.date) << "Capture: " << single.description << " (`"
        << single.dir << "`). Fitted groups: " << s->groups.ToString() << ".\n\n";
    if (sr.start == "grid") *md << grid_note << "\n\n";
    *md << OptimiserSection(single, sr.runs, s->timing, s->truth_images, cfg, plot);
  }
  s->literature_runs = std::move(starts[0].runs);
  return true;
}

// Control: Adam and Gauss–Newton from the literature start but with the truth's phase
// functions (held, as in every run), at the full budget: the difference to the
// literature-start runs is the bias that the phase mismatch causes in the fitted parameters.
bool PhaseKnownControls(const StudyConfig& cfg, const std::string& out, const SingleIncisor& s,
                        std::vector<RunResult>* runs, std::string* error) {
  const Capture& single = s.capture;
  Scene phase_known = single.scene;
  const ParameterLayout layout = LayoutOf(phase_known);
  std::vector<double> x = PackParameters(phase_known, layout);
  for (int i = 0; i < layout.size(); ++i) {
    const ParameterKind k = layout.kind(i);
    if (k == ParameterKind::kBeta || k == ParameterKind::kG) x[i] = single.truth_physical[i];
  }
  UnpackParameters(x, layout, &phase_known);
  for (const std::string& opt : Selected({"adam", "gauss_newton"})) {
    RunResult control;
    control.label = opt + ", phase known";
    if (!RunFit(single, phase_known, opt, s.groups, cfg.budget, s.timing, cfg,
                out + "/single/control_phase_known_" + opt, &control, error)) {
      return false;
    }
    runs->push_back(std::move(control));
  }
  return true;
}

// Fig. 9 ablation: Gauss–Newton, literature start, growing sets of fitted groups.
bool AblationSection(const Invocation& inv, const StudyConfig& cfg, const SingleIncisor& s,
                     std::ostringstream* md, std::string* error) {
  *md << AblationHeader(inv.command, inv.date, cfg);
  FitGroups a, b, cg;
  a.dentin = a.shape = false;
  cg.surface = true;
  const std::vector<std::pair<std::string, FitGroups>> ablation = {
      {"enamel", a}, {"enamel_dentin", b}, {"enamel_dentin_surface", cg}};
  for (const auto& [name, g] : ablation) {
    RunResult r;
    r.label = name;
    if (!RunFit(s.capture, s.capture.scene, "gauss_newton", g, cfg.ablation_budget, s.timing, cfg,
                inv.out + "/ablation/" + name, &r, error)) {
      return false;
    }
    *md << AblationRow(g, r);
  }
  *md << "\n";
  return true;
}

// (b): the optimisers from the literature start on the 14-tooth jaw (full mode, --jaw).
bool JawSection(const Invocation& inv, const StudyConfig& cfg, bool jaw_flag, int jaw_photo_spp,
                uint64_t seed, const FitGroups& groups, std::ostringstream* md,
                std::string* error) {
  *md << "## (b) 14-tooth jaw\n\n" << CommandLine(inv.command, inv.date);
  if (cfg.quick || !jaw_flag) {
    *md << "Skipped in this run (" << (cfg.quick ? "--quick" : "--nojaw") << "): no figures.\n\n";
    return true;
  }
  // Smaller photos at fewer spp than the incisor's: a jaw photo costs about 15 times as
  // much to render (every pixel sees a tooth, the gums or the cavity).
  StudyConfig jaw_cfg = cfg;
  jaw_cfg.photo_spp = jaw_photo_spp;
  jaw_cfg.eval_spp = std::max(1, jaw_photo_spp / 4);
  SyntheticCaptureOptions jo;
  jo.teeth = 14;
  jo.seed = seed;
  jo.spp = jaw_cfg.photo_spp;
  jo.cameras = 3;
  jo.lights = 14;
  jo.width = 96;
  jo.height = 72;
  Capture jaw;
  if (!MakeCapture("jaw", jo, 9, jaw_cfg, inv.out + "/jaw/capture", &jaw, error)) return false;
  EvaluationTiming jaw_timing;
  if (!TimeStartPoint(jaw, jaw.scene, cfg, &jaw_timing, error)) return false;
  const ImageErrors jaw_truth =
      EvaluateImages(jaw, jaw.truth_physical, jaw_cfg, &jaw.truth_renders);
  std::vector<RunResult> runs;
  if (!RunOptimizers(jaw, jaw.scene, Selected(kOptimizers), groups, cfg.budget, jaw_timing, jaw_cfg,
                     inv.out + "/jaw/literature_", &runs, error) ||
      !WriteRunsPlot(inv.out + "/convergence_jaw.png", runs, error)) {
    return false;
  }
  *md << "Capture: " << jaw.description << " (`" << jaw.dir
      << "`); every tooth has its own parameters, fitted jointly; medians pool all teeth.\n\n"
      << OptimiserSection(jaw, runs, jaw_timing, jaw_truth, jaw_cfg, "convergence_jaw.png");
  return true;
}

// The acceptance checks and the identifiability of (a)'s literature-start runs and controls.
// Standard errors: this capture, and the same tooth under the frontal rig (lights on the
// frontal hemisphere, grey backdrop), whose photos the analysis renders at 1 spp only (it
// reads their masks, not their pixels).
bool AcceptanceAndIdentifiability(const Invocation& inv, const StudyConfig& cfg,
                                  const SingleIncisor& s,
                                  const std::vector<RunResult>& checked_runs,
                                  std::ostringstream* md, std::string* error) {
  const Capture& single = s.capture;
  const int jacobian_spp = cfg.quick ? 16 : 128;
  ParameterCovariance fit_res, frontal_res;
  if (!AnalyseIdentifiability(single, s.groups, cfg.downsample, jacobian_spp, cfg, &fit_res,
                              error)) {
    return false;
  }
  {
    SyntheticCaptureOptions fo = s.options;
    fo.full_sphere_lights = false;
    fo.backdrop = true;
    Capture frontal;
    if (!MakeCapture("single incisor, frontal rig", fo, s.fitted_lights, cfg,
                     inv.out + "/single/capture_frontal_rig", &frontal, error, 1) ||
        !AnalyseIdentifiability(frontal, s.groups, cfg.downsample, jacobian_spp, cfg, &frontal_res,
                                error)) {
      return false;
    }
  }
  const ImageErrors& truth_images = s.truth_images;
  *md << "## Acceptance checks (single incisor, literature start)\n\n"
      << CommandLine(inv.command, inv.date)
      << (FLAGS_phase_known_controls
              ? "The rows '..., phase known' are the control runs: from the literature start "
                "with the true phase functions given (the same " +
                    Fmt("%g", cfg.budget) + " s budget).\n\n"
              : std::string("No control runs in this invocation (--nophase_known_controls).\n\n"))
      << AcceptanceSection(single, checked_runs, fit_res,
                           truth_images.held.Relative() / truth_images.fitted.Relative(),
                           cfg.quick);
  *md << "## Identifiability\n\n"
      << CommandLine(inv.command, inv.date)
      << IdentifiabilitySection(single, checked_runs, fit_res, frontal_res, jacobian_spp, cfg);
  return true;
}

int Main(const std::string& command) {
  if (FLAGS_out.empty()) {
    std::fprintf(stderr, "recovery_study: --out is required\n");
    return 2;
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const StudyConfig cfg = ConfigFromFlags();
  if (cfg.fit_spp < 1 || cfg.gn_spp < 1) return Fail("--fit_spp and --gn_spp must be >= 1");
  const std::string out = FLAGS_out;
  if (!FLAGS_evaluate.empty()) return EvaluateRuns(command, cfg, out);
  std::string error;
  if (!CheckOptimizersFlag(&error)) return Fail(error);
  if (!MakeDirectories(out, &error)) return Fail(error);
  const Invocation inv = {command, Now(), out};
  std::ostringstream md;
  md << ReportHeader(command, inv.date, cfg);
  SingleIncisor single;
  if (!MakeSingleIncisor(cfg, FLAGS_seed, out, &single, &error) ||
      !SingleIncisorSection(inv, cfg, FLAGS_grid_start, &single, &md, &error)) {
    return Fail(error);
  }
  std::vector<RunResult> checked_runs = single.literature_runs;
  if (FLAGS_phase_known_controls && !PhaseKnownControls(cfg, out, single, &checked_runs, &error)) {
    return Fail(error);
  }
  if (FLAGS_ablation) {
    if (!AblationSection(inv, cfg, single, &md, &error)) return Fail(error);
  } else {
    md << "## Fig. 9 ablation\n\nSkipped in this run (--noablation): no figures.\n\n";
  }
  if (!JawSection(inv, cfg, FLAGS_jaw, FLAGS_jaw_photo_spp, FLAGS_seed, single.groups, &md,
                  &error) ||
      !AcceptanceAndIdentifiability(inv, cfg, single, checked_runs, &md, &error)) {
    return Fail(error);
  }
  md << "---\nTotal wall time of this invocation: " << Fmt("%.1f", elapsed()) << " s.\n";
  if (!WriteFileAtomic(out + "/RESULTS.md", md.str(), &error)) return Fail(error);
  std::printf("recovery_study: wrote %s/RESULTS.md in %.1f s\n", out.c_str(), elapsed());
  return 0;
}

}  // namespace
}  // namespace ivory::study

int main(int argc, char** argv) {
  std::string command = "recovery_study";
  for (int i = 1; i < argc; ++i) command += std::string(" ") + argv[i];
  gflags::SetUsageMessage(
      "recovery_study --out=DIR [--quick] [--budget_seconds=S]: the recovery study of issue 6; "
      "writes DIR/RESULTS.md, DIR/convergence_{literature,grid,jaw}.png and the runs' solver "
      "outputs.\n  recovery_study --evaluate=RUN_DIR,... --capture=DIR --out=DIR "
      "[--eval_spp=N]: image and parameter errors of finished runs (their fit.json) against that "
      "capture.");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  FLAGS_logtostderr = true;
  google::InitGoogleLogging(argv[0]);
  return ivory::study::Main(command);
}
