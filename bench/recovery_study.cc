// recovery_study: the recovery study of issue 6. Renders synthetic captures with known truth,
// fits them with Adam, Gauss-Newton, L-BFGS and NCG at equal wall-clock budgets, and writes
// OUT/RESULTS.md (every figure from runs this program made, with the command line that made
// it), the convergence plots OUT/convergence_{literature,grid,jaw}.png and each run's solver
// outputs.
//
//   recovery_study --out=DIR [--quick] [--budget_seconds=S] [--threads=N]
//   recovery_study --evaluate=RUN_DIR,... --capture=DIR --out=DIR [--eval_spp=N]
//     the image errors of finished runs (their fit.json) against a capture the study wrote,
//     at more spp than the study's own table (its noise floor falls as 1/sqrt(spp)).
//
// (a) one incisor: 3 cameras x 14 lights; lights 9..13 and the whole "right" camera are held
//     out; (b) the 14-tooth jaw (full mode only). Starts: the literature values and (full mode)
//     the grid search of paper §7. --quick shrinks everything so that the test can run it.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "data/downsample.h"
#include "data/file_util.h"
#include "data/image.h"
#include "data/scene.h"
#include "data/scene_parameters.h"
#include "data/synthetic_capture.h"
#include "render/renderer.h"
#include "solver/convergence_plot.h"
#include "solver/fit_report.h"
#include "solver/fit_session.h"
#include "solver/grid_search_init.h"
#include "solver/parameter_covariance.h"
#include "solver/photo_problem.h"
#include "solver/scene_evaluator.h"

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
DEFINE_uint64(seed, 1, "Seed of the truth perturbation and the photos.");
DEFINE_string(evaluate, "",
              "Comma-separated run folders (each with a fit.json): skip the study and write "
              "OUT/EVALUATION.md, their image errors against --capture at --eval_spp.");
DEFINE_string(capture, "",
              "--evaluate: a capture the study wrote (OUT/single/capture: scene.json, "
              "truth.json, photos/, masks/).");
DEFINE_int32(fitted_lights, 9, "--evaluate: lights 0..N-1 were fitted (the study's split).");

namespace ivory {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Every optimiser on the literature start and the jaw; the grid start (a second start point,
// for the three optimisers the issue names) leaves Gauss–Newton out to keep the study's length.
const std::vector<std::string> kOptimizers = {"adam", "gauss_newton", "lbfgs", "ncg"};
const std::vector<std::string> kGridOptimizers = {"adam", "lbfgs", "ncg"};

std::string Fmt(const char* format, double v) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

struct StudyConfig {
  bool quick = false;
  int photo_spp = 64, fit_spp = 8, gn_spp = 32, hessian_spp = 64, eval_spp = 64, downsample = 2,
      holdout_every = 5;
  double budget = 1200, ablation_budget = 600;
  int threads = 0;
};

// A capture on disk with its photos, truth and photo sets.
struct Capture {
  std::string name, dir;
  Scene scene;  // loaded: literature parameters, photos, masks
  Scene truth;  // in memory
  std::vector<double> truth_physical;
  std::vector<int> training, held_lights, held_camera, holdout;
  // The truth rendered with the image-error renders' two seeds (EvaluateImages): per photo.
  std::vector<std::array<std::vector<Rgb>, 2>> truth_renders;
  double render_seconds = 0;
  std::string description;
};

// The study's split: the "right" camera and the lights from `fitted_lights` on are held out.
void SplitPhotos(int fitted_lights, Capture* c) {
  for (size_t i = 0; i < c->scene.images.size(); ++i) {
    const Photo& p = c->scene.images[i];
    if (p.camera == "right") {
      c->held_camera.push_back(i);
    } else if (p.light_index >= fitted_lights) {
      c->held_lights.push_back(i);
    } else {
      c->training.push_back(i);
    }
  }
  c->holdout = c->held_lights;
  c->holdout.insert(c->holdout.end(), c->held_camera.begin(), c->held_camera.end());
}

// Photos at `photo_spp` (0: cfg.photo_spp); an analysis that does not read the photos' pixels
// (the standard errors) can take 1.
bool MakeCapture(const std::string& name, const SyntheticCaptureOptions& o, int fitted_lights,
                 const StudyConfig& cfg, const std::string& dir, Capture* c, std::string* error,
                 int photo_spp = 0) {
  if (photo_spp <= 0) photo_spp = cfg.photo_spp;
  c->name = name;
  c->dir = dir;
  Scene capture;
  if (!BuildSyntheticCapture(o, &capture, &c->truth, error)) return false;
  std::unique_ptr<Renderer> renderer = Renderer::Create(c->truth, error);
  if (!renderer) return false;
  if (!WriteSyntheticCapture(dir, capture, c->truth, error)) return false;
  const auto start = std::chrono::steady_clock::now();
  for (size_t i = 0; i < c->truth.images.size(); ++i) {
    const Photo& photo = c->truth.images[i];
    RenderOptions ro;
    ro.spp = photo_spp;
    ro.max_depth = o.max_depth;
    ro.seed = PhotoRenderSeed(o.seed, i);
    ro.threads = cfg.threads;
    const Image image = renderer->Render(photo.camera_index, photo.light_index, ro);
    if (!WriteExr(ResolvePath(dir, photo.file), image, error)) return false;
  }
  c->render_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!LoadScene(dir + "/scene.json", SceneLoadOptions(), &c->scene, error)) return false;
  const ParameterLayout layout = LayoutOf(c->scene);
  if (LayoutOf(c->truth).size() != layout.size()) {
    *error = dir + ": the truth's parameter layout differs from the capture's";
    return false;
  }
  c->truth_physical = PackParameters(c->truth, layout);
  SplitPhotos(fitted_lights, c);
  std::ostringstream d;
  d << o.teeth << " tooth/teeth, " << o.cameras << " camera(s) x " << o.lights << " lights"
    << (o.full_sphere_lights ? " on the whole sphere (transillumination)"
                             : " on the frontal hemisphere")
    << (o.teeth == 1 ? (o.backdrop ? ", grey backdrop" : ", no backdrop") : "") << ", " << o.width
    << "x" << o.height << " px photos at " << photo_spp << " spp (seed " << o.seed
    << "); fitted: " << c->training.size() << " photos (lights 0.." << fitted_lights - 1
    << ", cameras other than \"right\"); held out: " << c->held_lights.size()
    << " photos of further lights, " << c->held_camera.size()
    << " photos of the \"right\" camera; fit at 1/" << cfg.downsample << " resolution with "
    << cfg.fit_spp << " spp per pass; photos rendered in " << Fmt("%.1f", c->render_seconds)
    << " s";
  c->description = d.str();
  return true;
}

// Sums over photos of squared error, squared reference and valid pixel-channels; sq_model: the
// squared difference of the expected images of the run and of the truth, without the photos'
// or the renders' noise, estimated without bias as Σ (f₁ − t₁)(f₂ − t₂) from two independent
// pairs of renders (each pair shares its seed, which keeps the estimate's variance low).
struct ImageSums {
  double sq_err = 0, sq_ref = 0, count = 0, sq_model = 0, sq_model_sq = 0;
  double Rmse() const { return count > 0 ? std::sqrt(sq_err / count) : kNaN; }
  double Relative() const { return sq_ref > 0 ? std::sqrt(sq_err / sq_ref) : kNaN; }
  // An unbiased estimate can come out below 0 when the expected images agree: 0 then.
  double ModelRelative() const {
    return sq_ref > 0 ? std::sqrt(std::max(0.0, sq_model) / sq_ref) : kNaN;
  }
  // The relative error whose square is two standard errors of the estimate (pixel-channels
  // taken as independent): ModelRelative() below it is not resolved from the noise.
  double ModelNoiseFloor() const {
    if (!(sq_ref > 0) || count < 2) return kNaN;
    const double variance = std::max(0.0, sq_model_sq - sq_model * sq_model / count);
    return std::sqrt(2 * std::sqrt(variance) / sq_ref);
  }
};

struct ImageErrors {
  ImageSums fitted, held_lights, held_camera, held;
};

std::string FormatModelError(const ImageSums& s) {
  return Fmt("%.4f", s.ModelRelative()) + " (floor " + Fmt("%.4f", s.ModelNoiseFloor()) + ")";
}

// Held-out over fitted error the parameters cause; NaN when either is below its noise floor.
double ModelRatio(const ImageErrors& e) {
  if (!(e.fitted.ModelRelative() > e.fitted.ModelNoiseFloor()) ||
      !(e.held.ModelRelative() > e.held.ModelNoiseFloor())) {
    return kNaN;
  }
  return e.held.ModelRelative() / e.fitted.ModelRelative();
}

std::string FormatModelRatio(const ImageErrors& e) {
  const double r = ModelRatio(e);
  return std::isfinite(r) ? Fmt("%.3f", r) : std::string("below the noise floor");
}

// Renders the photos of `capture` at full resolution from `physical`, twice at eval_spp / 2
// with two fixed seeds, and compares their mean with the photos and each render with the
// truth's render of the same seed (c.truth_renders); `record_truth` (rendering the truth
// itself) receives the renders instead, to become c.truth_renders.
ImageErrors EvaluateImages(const Capture& c, const std::vector<double>& physical,
                           const StudyConfig& cfg,
                           std::vector<std::array<std::vector<Rgb>, 2>>* record_truth = nullptr) {
  if (record_truth) record_truth->assign(c.scene.images.size(), {});
  constexpr uint64_t kSeeds[2] = {0x5eed5eedULL, 0x5eed5eefULL};  // not the photos' seeds
  SceneEvaluatorOptions eo;
  eo.render.spp = std::max(1, cfg.eval_spp / 2);
  eo.render.threads = cfg.threads;
  SceneEvaluator evaluator(c.scene, eo);
  const std::vector<double> u = ToUnconstrained(physical, evaluator.layout());
  evaluator.SetUnconstrained(u.data());
  auto evaluate = [&](const std::vector<int>& photos, ImageSums* sums, ImageSums* also) {
    for (int i : photos) {
      const Photo& photo = evaluator.scene().images[i];
      std::array<std::vector<Rgb>, 2> f;
      for (int k = 0; k < 2; ++k) {
        evaluator.set_seed(kSeeds[k]);
        f[k] = evaluator.EvaluatePhoto(i, false, true).rendered;
      }
      if (record_truth) (*record_truth)[i] = f;
      const std::array<std::vector<Rgb>, 2>& t = record_truth ? f : c.truth_renders[i];
      CHECK(t[0].size() == f[0].size() && t[1].size() == f[1].size())
          << "the truth's renders are recorded first";
      ImageSums s;
      for (size_t p = 0; p < f[0].size(); ++p) {
        if (!photo.mask.pixels.empty() && photo.mask.pixels[p] == 0) continue;
        for (int ch = 0; ch < 3; ++ch) {
          const double ref = photo.image.pixels[3 * p + ch];
          const double d = 0.5 * (f[0][p][ch] + f[1][p][ch]) - ref;
          s.sq_err += d * d;
          s.sq_ref += ref * ref;
          const double m = (f[0][p][ch] - t[0][p][ch]) * (f[1][p][ch] - t[1][p][ch]);
          s.sq_model += m;
          s.sq_model_sq += m * m;
          s.count += 1;
        }
      }
      for (ImageSums* sum : {sums, also}) {
        if (!sum) continue;
        sum->sq_err += s.sq_err;
        sum->sq_ref += s.sq_ref;
        sum->sq_model += s.sq_model;
        sum->sq_model_sq += s.sq_model_sq;
        sum->count += s.count;
      }
    }
  };
  ImageErrors out;
  evaluate(c.training, &out.fitted, nullptr);
  evaluate(c.held_lights, &out.held_lights, &out.held);
  evaluate(c.held_camera, &out.held_camera, &out.held);
  return out;
}

// Mean distance (mm) between the recovered and the true dentin surfaces, vertex to
// corresponding vertex of the blend shape B0 + Σ c_k (B_k − B0), averaged over teeth.
double DentinSurfaceDistance(const Scene& scene, const ParameterLayout& layout,
                             const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0;
  int n = 0;
  for (size_t t = 0; t < scene.teeth.size(); ++t) {
    const Tooth& tooth = scene.teeth[t];
    if (tooth.dentin_modes.size() != 3) continue;
    const int w = layout.ToothDentinWeights(static_cast<int>(t));
    for (int v = 0; v < tooth.dentin_mesh.num_vertices(); ++v) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      for (int k = 0; k < 3; ++k) {
        d += (a[w + k] - b[w + k]) *
             (tooth.dentin_modes[k].positions[v] - tooth.dentin_mesh.positions[v]);
      }
      sum += d.norm();
      ++n;
    }
  }
  return n > 0 ? sum / n : kNaN;
}

struct EvaluationTiming {
  double image = 0, gradient = 0, holdout = 0, wall = 0;
  // Expected seconds per Adam iteration: one evaluation plus the amortised held-out pass.
  double PerIteration(const StudyConfig& cfg) const {
    return wall + (cfg.holdout_every > 0 ? holdout / cfg.holdout_every : 0.0);
  }
};

// One evaluation of every training photo with its gradient, and one image pass of the
// held-out photos, at the evaluator's current parameters: where an iteration's time goes.
EvaluationTiming TimeEvaluationOnce(SceneEvaluator* evaluator, const Capture& c) {
  EvaluationTiming t;
  const auto start = std::chrono::steady_clock::now();
  for (int i : c.training) {
    const PhotoEvaluation e = evaluator->EvaluatePhoto(i, true);
    t.image += e.image_stats.seconds;
    t.gradient += e.gradient_stats.seconds;
  }
  t.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (int i : c.holdout) t.holdout += evaluator->EvaluatePhoto(i, false).image_stats.seconds;
  return t;
}

// The median of three (per component): the machine may be shared, and one slow repetition
// should not set the breakdown.
EvaluationTiming TimeEvaluation(SceneEvaluator* evaluator, const Capture& c) {
  std::vector<EvaluationTiming> t;
  for (int k = 0; k < 3; ++k) t.push_back(TimeEvaluationOnce(evaluator, c));
  auto median = [&](double EvaluationTiming::*m) {
    std::vector<double> v = {t[0].*m, t[1].*m, t[2].*m};
    std::sort(v.begin(), v.end());
    return v[1];
  };
  EvaluationTiming out;
  out.image = median(&EvaluationTiming::image);
  out.gradient = median(&EvaluationTiming::gradient);
  out.holdout = median(&EvaluationTiming::holdout);
  out.wall = median(&EvaluationTiming::wall);
  return out;
}

struct RunResult {
  std::string label, optimizer, dir;
  bool interrupted = false;    // stopped by the budget (false: the optimiser stopped itself)
  int planned_iterations = 0;  // Adam and Gauss–Newton: the count planned from the budget
  std::vector<ConvergenceRow> rows;
  std::vector<double> initial, final_values;
  std::vector<bool> free;
  std::map<std::string, double> initial_error, final_error;
  ImageErrors images;
  double seconds_per_iteration = kNaN;
  int iterations = 0;
  int restarts = 0;  // line searches restarted after stopping before the budget
  double dentin_distance_initial = kNaN, dentin_distance_final = kNaN;
};

// One FitSession on `start` (full-resolution scene) for at most `budget` seconds.
bool RunSession(const Capture& c, const Scene& start, const std::string& optimizer,
                const FitGroups& groups, double budget, int planned_iterations, uint64_t seed,
                const StudyConfig& cfg, const std::string& dir,
                std::unique_ptr<FitSession>* session, std::unique_ptr<SceneEvaluator>* evaluator,
                bool* interrupted, std::string* error) {
  Scene working;
  if (!DownsampleScene(start, cfg.downsample, &working, error)) return false;
  SceneEvaluatorOptions eo;
  eo.render.spp = optimizer == "gauss_newton" ? cfg.gn_spp : cfg.fit_spp;
  eo.render.seed = seed;
  eo.render.threads = cfg.threads;
  *evaluator = std::make_unique<SceneEvaluator>(working, eo);
  FitOptions fo;
  if (!ParseOptimizer(optimizer, &fo.optimizer, error)) return false;
  fo.hessian_spp = cfg.hessian_spp;
  // The line searches run until the budget ends them; Adam and Gauss–Newton for the iterations
  // that fit in it (learning-rate decay and iterate averaging are defined over a known count),
  // with the budget as a backstop that returns the tail average so far.
  const bool planned = optimizer == "adam" || optimizer == "gauss_newton";
  fo.schedule = {{groups, planned ? planned_iterations : 1000000}};
  fo.average_on_stop = true;
  fo.checkpoint_every = 1000000;  // only at the end: checkpoints would eat the budget
  fo.holdout_every = cfg.holdout_every;
  fo.out_dir = dir;
  fo.progress = false;
  fo.max_seconds = budget;  // ends the run as a stop request would, with the tail average
  *session = std::make_unique<FitSession>(start, evaluator->get(), c.training, c.holdout, fo);
  if (!(*session)->Run(interrupted, error)) return false;
  // Only the budget may stop a study run early (there is no signal handler here).
  CHECK(!*interrupted || (*session)->stop_reason() == StopReason::kTimeBudget);
  return true;
}

// Runs `optimizer` until the budget is spent. A Ceres line search that stops early (its
// tolerances, or a line search that finds no decrease on the frozen-seed Monte Carlo loss) is
// restarted from where it stopped with fresh seeds, so every optimiser gets the whole budget.
//
// Adam and Gauss–Newton run the iterations that 0.9 of the budget allows by the timing measured
// before the runs (Gauss–Newton: its passes at gn_spp, after its matrix: two Jacobian renders
// at hessian_spp, each costed as a gradient pass), at least 10 and 6, so that the averaged tail
// ends inside the budget.
int PlannedIterations(const std::string& optimizer, double budget, const EvaluationTiming& t,
                      const StudyConfig& cfg) {
  if (optimizer == "gauss_newton") {
    const double scale = double(cfg.gn_spp) / cfg.fit_spp;
    // The held-out loss is rendered at the evaluator's spp too.
    const double per_iteration =
        (t.wall + (cfg.holdout_every > 0 ? t.holdout / cfg.holdout_every : 0.0)) * scale;
    const double matrix = 2 * t.gradient * double(cfg.hessian_spp) / cfg.fit_spp;
    return std::max(6, static_cast<int>((0.9 * budget - matrix) / std::max(per_iteration, 1e-6)));
  }
  return std::max(10, static_cast<int>(0.9 * budget / std::max(t.PerIteration(cfg), 1e-6)));
}

bool RunFit(const Capture& c, const Scene& start, const std::string& optimizer,
            const FitGroups& groups, double budget, const EvaluationTiming& timing,
            const StudyConfig& cfg, const std::string& dir, RunResult* r, std::string* error) {
  const int planned_iterations = PlannedIterations(optimizer, budget, timing, cfg);
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const ParameterLayout layout = LayoutOf(c.scene);
  Scene current = start;
  uint64_t seed = c.scene.render.seed;
  bool interrupted = false;
  for (int session_index = 0; !interrupted; ++session_index) {
    const double left = budget - elapsed();
    // A restart needs time for at least a few evaluations to be worth it.
    if (session_index > 0 && (left < 1.0 || left < 3 * r->seconds_per_iteration)) break;
    const double offset_seconds = elapsed();
    std::unique_ptr<FitSession> session;
    std::unique_ptr<SceneEvaluator> evaluator;
    if (!RunSession(c, current, optimizer, groups, left, planned_iterations, seed, cfg, dir,
                    &session, &evaluator, &interrupted, error)) {
      return false;
    }
    const int offset_iteration = r->rows.empty() ? 0 : r->rows.back().iteration + 1;
    const std::vector<ConvergenceRow>& rows = session->rows();
    // A restart's first row is the point the previous session ended at.
    for (size_t i = session_index > 0 ? 1 : 0; i < rows.size(); ++i) {
      ConvergenceRow row = rows[i];
      row.iteration += offset_iteration;
      row.seconds += offset_seconds;
      r->rows.push_back(std::move(row));
    }
    if (session_index == 0) {
      r->initial = session->initial_physical();
      r->free = session->FreeMaskOfAllStages();
    }
    r->final_values = session->final_physical();
    r->restarts = session_index;
    if (r->rows.size() >= 2) {
      r->seconds_per_iteration = (r->rows.back().seconds - r->rows.front().seconds) /
                                 (static_cast<double>(r->rows.size()) - 1);
    }
    UnpackParameters(r->final_values, layout, &current);
    seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
    if (seed == 0) seed = 1;
    // Adam and Gauss–Newton run their planned iterations (or until the budget stops them).
    if (optimizer == "adam" || optimizer == "gauss_newton") break;
  }
  r->optimizer = optimizer;
  r->planned_iterations =
      optimizer == "adam" || optimizer == "gauss_newton" ? planned_iterations : 0;
  r->dir = dir;
  r->interrupted = interrupted;
  r->iterations = r->rows.size() >= 2 ? static_cast<int>(r->rows.size()) - 1 : 0;
  r->initial_error = MedianRelativeErrorByGroup(layout, r->initial, c.truth_physical, r->free);
  r->final_error = MedianRelativeErrorByGroup(layout, r->final_values, c.truth_physical, r->free);
  if (groups.shape) {
    r->dentin_distance_initial =
        DentinSurfaceDistance(c.scene, layout, r->initial, c.truth_physical);
    r->dentin_distance_final =
        DentinSurfaceDistance(c.scene, layout, r->final_values, c.truth_physical);
  }
  r->images = EvaluateImages(c, r->final_values, cfg);
  const std::string report =
      FormatFitReport(layout, r->initial, r->final_values, &c.truth_physical, r->free);
  if (!WriteFileAtomic(dir + "/fit_report.txt", report, error)) return false;
  // convergence.csv holds the last session only; this one merges the restarts.
  std::ostringstream csv;
  csv.precision(10);
  csv << "iteration,seconds,train_loss,holdout_loss\n";
  for (const ConvergenceRow& row : r->rows) {
    csv << row.iteration << "," << row.seconds << "," << row.train_loss << ",";
    if (std::isfinite(row.holdout_loss)) csv << row.holdout_loss;
    csv << "\n";
  }
  if (!WriteFileAtomic(dir + "/convergence_merged.csv", csv.str(), error)) return false;
  LOG(INFO) << c.name << " " << r->label << ": " << r->iterations << " iterations, " << r->restarts
            << " restarts, " << Fmt("%.3f", r->seconds_per_iteration)
            << " s/it, held-out rel. RMSE " << Fmt("%.4f", r->images.held.Relative());
  return true;
}

ConvergenceSeries SeriesOf(const RunResult& r) {
  ConvergenceSeries s;
  s.label = r.optimizer;
  for (const ConvergenceRow& row : r.rows) {
    s.iteration.push_back(row.iteration);
    s.seconds.push_back(row.seconds);
    s.train_loss.push_back(row.train_loss);
    s.holdout_loss.push_back(row.holdout_loss);
  }
  return s;
}

std::vector<std::string> GroupsOf(const std::vector<RunResult>& runs) {
  std::vector<std::string> groups;
  for (const RunResult& r : runs) {
    for (const auto& kv : r.final_error) {
      if (std::find(groups.begin(), groups.end(), kv.first) == groups.end()) {
        groups.push_back(kv.first);
      }
    }
  }
  return groups;
}

double Lookup(const std::map<std::string, double>& m, const std::string& k) {
  auto it = m.find(k);
  return it == m.end() ? kNaN : it->second;
}

// The image-error table, one row per (label, errors).
std::string ImageErrorTable(const std::vector<std::pair<std::string, ImageErrors>>& rows) {
  std::ostringstream md;
  md << "| run | fitted RMSE | fitted rel. | held-out lights rel. | held-out camera rel. | "
        "all held-out RMSE | all held-out rel. | held-out / fitted | fitted rel., vs truth "
        "render | held-out rel., vs truth render | held-out / fitted, vs truth render |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [label, e] : rows) {
    md << "| " << label << " | " << Fmt("%.5f", e.fitted.Rmse()) << " | "
       << Fmt("%.4f", e.fitted.Relative()) << " | " << Fmt("%.4f", e.held_lights.Relative())
       << " | " << Fmt("%.4f", e.held_camera.Relative()) << " | " << Fmt("%.5f", e.held.Rmse())
       << " | " << Fmt("%.4f", e.held.Relative()) << " | "
       << Fmt("%.3f", e.held.Relative() / e.fitted.Relative()) << " | "
       << FormatModelError(e.fitted) << " | " << FormatModelError(e.held) << " | "
       << FormatModelRatio(e) << " |\n";
  }
  return md.str();
}

// The markdown of one start of one capture: parameter, image and timing tables.
std::string OptimiserSection(const Capture& c, const std::vector<RunResult>& runs,
                             const EvaluationTiming& timing, const ImageErrors& truth_images,
                             const StudyConfig& cfg, const std::string& plot) {
  std::ostringstream md;
  md << "Budget: " << cfg.budget << " s of wall clock per optimiser. Held-out loss evaluated "
     << "every " << cfg.holdout_every
     << " iteration(s), inside the budget. The budget stops a run at the end of the iteration "
        "in progress, so the last iteration may overrun it.\n\n";
  md << "### Parameter error vs truth (median over the free scalars of each group)\n\n"
     << "Relative error |x - x*| / |x*|; dentin_weights absolute. 'start' is the starting "
        "point.\n\n"
     << "| group | start |";
  for (const RunResult& r : runs) md << " " << r.label << " |";
  md << "\n|---|---|";
  for (size_t i = 0; i < runs.size(); ++i) md << "---|";
  md << "\n";
  for (const std::string& g : GroupsOf(runs)) {
    md << "| " << g << " | " << Fmt("%.4f", Lookup(runs[0].initial_error, g)) << " |";
    for (const RunResult& r : runs) md << " " << Fmt("%.4f", Lookup(r.final_error, g)) << " |";
    md << "\n";
  }
  std::vector<std::pair<std::string, ImageErrors>> rows = {{"truth", truth_images}};
  for (const RunResult& r : runs) rows.push_back({r.label, r.images});
  md << "| dentin surface distance, mm (corresponding vertices) | "
     << Fmt("%.4f", runs[0].dentin_distance_initial) << " |";
  for (const RunResult& r : runs) md << " " << Fmt("%.4f", r.dentin_distance_final) << " |";
  md << "\n\n### Image error at the final parameters (" << cfg.eval_spp
     << " spp renders, full photo resolution, valid pixels)\n\n"
     << "Relative RMSE = RMSE / RMS of the photo. 'truth' renders the true parameters: the Monte "
        "Carlo floor of the photos and renders, which dominates every row (the held-out lights "
        "and camera see less light, so their relative floor is higher). The last three columns "
        "take the photos' and the renders' noise out: the difference to the truth rendered with "
        "the same seed, estimated without bias from two independent render pairs as "
        "sqrt(sum (f1 - t1)(f2 - t2) / sum photo^2) — the image error the parameters cause, "
        "0 for the truth (a negative estimate, i.e. agreement within the noise, shows as 0); "
        "'floor' is the error at which that estimate is two of its standard errors, below "
        "which it does not resolve an error from the noise.\n\n"
     << ImageErrorTable(rows);
  md << "\n### Time per iteration and where it goes\n\n"
     << "Measured at the start point (median of 3 repetitions): one evaluation of all "
     << c.training.size() << " training photos = image pass " << Fmt("%.3f", timing.image)
     << " s + gradient pass " << Fmt("%.3f", timing.gradient) << " s (" << Fmt("%.3f", timing.wall)
     << " s wall with the loss sums); the held-out image pass of " << c.holdout.size()
     << " photos takes " << Fmt("%.3f", timing.holdout) << " s, i.e. "
     << Fmt("%.3f", timing.holdout / cfg.holdout_every)
     << " s per iteration amortised. 'Overhead' = s/it - (image + gradient + amortised held-out): "
        "optimiser bookkeeping (Ceres or Adam) plus, for the line searches, the extra function "
        "evaluations of the line search; 'evaluations / it' = (s/it - held-out) / (image + "
        "gradient). Timings are wall clock on this machine: when it is shared, the breakdown and "
        "the iteration times are measured under different loads (a small negative overhead is "
        "that noise).\n\n"
     << "Line searches that stop before the budget (tolerances, or no decrease found on the "
        "frozen-seed loss) are restarted from their last point with fresh seeds; 'restarts' "
        "counts them, and 'iterations' counts rows of the merged convergence log.\n\n"
     << "Adam and Gauss-Newton plan their iteration count from the budget (their averaged tail "
        "must end inside it); 'stopped by' says whether the plan or the budget ended the run (a "
        "budget stop returns the tail average so far). Gauss-Newton's image and gradient passes "
        "run at "
     << cfg.gn_spp << " spp instead of " << cfg.fit_spp << " (the columns below are at "
     << cfg.fit_spp
     << " spp), and its overhead includes its matrix, two Jacobian renders per photo at "
     << cfg.hessian_spp << " spp once per run.\n\n"
     << "| run | iterations | restarts | stopped by | s / iteration | image pass s | gradient pass "
        "s | "
        "overhead s | evaluations / it |\n|---|---|---|---|---|---|---|---|---|\n";
  const double render = timing.image + timing.gradient;
  const double held = timing.holdout / cfg.holdout_every;
  for (const RunResult& r : runs) {
    md << "| " << r.label << " | " << r.iterations << " | " << r.restarts << " | "
       << (r.planned_iterations > 0
               ? (r.interrupted ? "budget (plan: " + std::to_string(r.planned_iterations) + ")"
                                : "plan (" + std::to_string(r.planned_iterations) + ")")
               : (r.interrupted ? "budget" : "budget (too little left to restart)"))
       << " | " << Fmt("%.3f", r.seconds_per_iteration) << " | " << Fmt("%.3f", timing.image)
       << " | " << Fmt("%.3f", timing.gradient) << " | "
       << Fmt("%.3f", r.seconds_per_iteration - render - held) << " | "
       << Fmt("%.2f", (r.seconds_per_iteration - held) / render) << " |\n";
  }
  md << "\n### Convergence\n\n![convergence](" << plot
     << ")\n\nTraining loss: Adam's and Gauss-Newton's are evaluated with fresh Monte Carlo "
        "seeds every iteration (Gauss-Newton's at its higher spp: less noisy, and lower, since "
        "the loss includes the renders' own variance, which falls with spp), the line "
        "searches' with frozen seeds; the held-out loss (dashed) uses one fixed seed "
        "per session (a line-search restart draws a new one, so its held-out curve may jump at "
        "a restart). The image errors above, rendered with one fixed seed for every run, are "
        "the comparable measure.\n\nSolver outputs (fit.json, convergence.csv, "
        "fit_report.txt): ";
  for (const RunResult& r : runs) md << "`" << r.dir << "` ";
  md << "\n\n";
  return md.str();
}

// The standard errors of ParameterCovariance at the truth, for the fitted photos of `c` at
// 1/downsample resolution and the free parameters of `groups`.
bool AnalyseIdentifiability(const Capture& c, const FitGroups& groups, int downsample,
                            int jacobian_spp, const StudyConfig& cfg, ParameterCovariance* out,
                            std::string* error) {
  Scene truth = c.scene;
  UnpackParameters(c.truth_physical, LayoutOf(truth), &truth);
  Scene working;
  if (!DownsampleScene(truth, downsample, &working, error)) return false;
  ParameterCovarianceOptions o;
  o.jacobian_spp = jacobian_spp;
  o.variance_spp = cfg.quick ? 8 : 16;
  o.photo_spp = cfg.photo_spp;
  o.downsample = downsample;
  o.threads = cfg.threads;
  const std::vector<bool> free = PhotoProblem::FreeMask(LayoutOf(working), groups);
  return EstimateParameterCovariance(working, c.training, free, o, out, error);
}

// |x - x*| / |x*| of scalar i of a run's final values (absolute where the truth is 0).
double ScalarError(const RunResult& r, const Capture& c, int i) {
  const double t = c.truth_physical[i];
  return std::abs(r.final_values[i] - t) / (t != 0 ? std::abs(t) : 1.0);
}

std::string FormatRelativeError(double e) {
  return std::isfinite(e) ? Fmt("%.4f", e) : std::string("not identified");
}

// Per free scalar: the standard errors the photos allow (this capture, and the frontal rig),
// and each optimiser's final relative error.
std::string IdentifiabilitySection(const Capture& c, const std::vector<RunResult>& runs,
                                   const ParameterCovariance& fit_res,
                                   const ParameterCovariance& frontal, int jacobian_spp,
                                   const StudyConfig& cfg) {
  std::ostringstream md;
  const Camera& camera = c.scene.cameras[0];
  const double distance = camera.world_to_camera.col(3).norm();
  md << "**Standard errors from the photos' noise** (solver/parameter_covariance.h: the "
        "sandwich covariance A^-1 B A^-1 of the least-squares fit at the true parameters, A from "
        "cross products of two independent Jacobian renders at "
     << jacobian_spp
     << " spp per photo, B from the photos' per-pixel variance measured by "
        "repeated renders and scaled to "
     << cfg.photo_spp
     << " spp). This is the error no optimiser can beat with these photos; 'information z' is "
        "the photos' sensitivity to the parameter over the Jacobians' own noise (below 3, or "
        "loading on a direction without information: 'not identified'). Fitted photos at 1/"
     << cfg.downsample << " resolution (" << Fmt("%.1f", fit_res.seconds) << " s"
     << "); the column 'frontal rig' repeats the analysis for the same tooth, cameras and "
        "photo counts with the lights on the frontal hemisphere only and the grey backdrop "
        "behind the tooth (the in-mouth setting of the jaw, "
     << Fmt("%.1f", frontal.seconds) << " s)";
  md << ". One fitted pixel spans about " << Fmt("%.2f", distance / (camera.fx / cfg.downsample))
     << " mm on the tooth (camera " << Fmt("%.0f", distance) << " mm away).\n\n";
  md << "| parameter | truth | rel. std. error | information z | strongest correlation |";
  md << " rel. std. error, frontal rig |";
  for (const RunResult& r : runs) md << " " << r.label << " error |";
  md << "\n|---|---|---|---|---|";
  md << "---|";
  for (size_t i = 0; i < runs.size(); ++i) md << "---|";
  md << "\n";
  std::vector<std::string> unidentified, weak, strong;
  for (size_t k = 0; k < fit_res.parameters.size(); ++k) {
    const int i = fit_res.parameters[k];
    const std::string& name = fit_res.names[k];
    md << "| " << name << " | " << Fmt("%.4g", fit_res.values[k]) << " | "
       << FormatRelativeError(fit_res.relative_error[k]) << " | "
       << Fmt("%.1f", fit_res.information_z[k]) << " | " << Fmt("%+.2f", fit_res.correlation[k])
       << " " << fit_res.names[fit_res.most_correlated[k]] << " |";
    {
      double e = std::numeric_limits<double>::infinity();
      for (size_t q = 0; q < frontal.parameters.size(); ++q) {
        if (frontal.parameters[q] == i) e = frontal.relative_error[q];
      }
      md << " " << FormatRelativeError(e) << " |";
    }
    for (const RunResult& r : runs) md << " " << Fmt("%.4f", ScalarError(r, c, i)) << " |";
    md << "\n";
    const double rel = fit_res.relative_error[k];
    if (!std::isfinite(rel)) {
      unidentified.push_back("`" + name + "`");
    } else if (rel > 0.10 / 3) {
      weak.push_back("`" + name + "` (" + Fmt("%.3f", rel) + ")");
    } else {
      strong.push_back("`" + name + "`");
    }
  }
  auto list = [](const std::vector<std::string>& v) {
    std::string s;
    for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
    return s.empty() ? std::string("none") : s;
  };
  md << "\n**What these photos determine.** Within 10 % at three standard errors: " << list(strong)
     << ". Identified, but with a standard error above 3.3 %: " << list(weak)
     << ". Not identified (the photos' sensitivity is below the renders' noise): "
     << list(unidentified) << ".\n\n";
  // Per optimiser: how many identified scalars ended within 3 standard errors of the truth.
  md << "| run | identified scalars within 3 std. errors | within 10 % |\n|---|---|---|\n";
  for (const RunResult& r : runs) {
    int n = 0, in3 = 0, in10 = 0;
    for (size_t k = 0; k < fit_res.parameters.size(); ++k) {
      if (!std::isfinite(fit_res.standard_error[k])) continue;
      const int i = fit_res.parameters[k];
      const double d = std::abs(r.final_values[i] - c.truth_physical[i]);
      ++n;
      in3 += d <= 3 * fit_res.standard_error[k];
      in10 += d <= 0.10 * std::abs(c.truth_physical[i]);
    }
    md << "| " << r.label << " | " << in3 << " / " << n << " | " << in10 << " / " << n << " |\n";
  }
  md << "\n";
  md << "**Why, and what would make a parameter identifiable (the model's physics; the numbers "
        "are above).** Compare the two standard-error columns. Under the frontal rig a tooth is "
        "seen in reflection only: the dentin core is optically thick (sigma_t about 5-6 /mm, "
        "millimetres deep, albedo about 0.9), so the light it returns is set by its albedo (and "
        "phase function), while its extinction only sets the diffusion length, a blur of a "
        "fraction of a millimetre, comparable to the fitted pixel footprint above; the enamel is "
        "thin (optical "
        "thickness about 1) and nearly clear, so its extinction changes how much of the "
        "dentin's colour shows through, which a change of the dentin's extinction or of the "
        "albedos mimics (the strongest correlations name these trade-offs). With lights behind "
        "and beside the tooth, light that has crossed the crown reaches the cameras attenuated "
        "by exp(-sigma_t d) over known thicknesses d, which separates the extinctions from the "
        "albedos. So for an in-mouth capture (lights in front only), what would make the "
        "extinctions identifiable: transillumination (a light behind the teeth, or a dark "
        "background seen through the incisal edge), pixels smaller than the diffusion length, "
        "or more photons: standard errors fall as one over the square root of photo spp x "
        "photos. A parameter that is not identified is set by the start and the optimiser's "
        "noise, not by the photos; a prior on it (the literature spread) is then the honest "
        "estimate. The phase functions (beta, g1, g2) are not fitted here (held at the "
        "literature values while the truth perturbs them by up to 0.05): the fitted extinctions "
        "and albedos absorb that mismatch, a bias the standard errors do not include; the "
        "columns '..., phase known' (the same runs with the true phase functions given) "
        "measure it. Fitting the phase as well does not help: with --fit=...,phase the "
        "extinctions trade against the anisotropies (the similarity relation: what the photos "
        "see of a scattering medium is mostly its reduced scattering sigma_s (1 - g)), and "
        "ivory_solve --standard_errors reports g2 and the dentin extinctions as not identified. "
        "What would make the extinctions identifiable together with the phase: a measured "
        "phase function (goniometry of thin sections, as in the literature the start comes "
        "from), or views of the single-scattering lobe itself (grazing, thin incisal edges at "
        "finer pixels).\n\n";
  return md.str();
}

std::string AcceptanceSection(const Capture& c, const std::vector<RunResult>& runs,
                              const ParameterCovariance& cov, double truth_ratio, bool quick) {
  std::ostringstream md;
  if (quick) {
    md << "*Quick mode: 16 spp photos, tiny images and a budget of seconds are far from the "
          "acceptance setting (64 spp, default settings, full budget); the checks are printed "
          "for completeness, not as a verdict.*\n\n";
  }
  md << "The second column is the acceptance as stated; the third restricts it to the scalars "
        "the photos identify (see Identifiability: the others are set by the start, not by the "
        "photos). The last two columns are the held-out criterion as stated (RMSE against the "
        "photos, whose Monte Carlo floor differs between the fitted and the held-out photos: "
        "the truth itself scores "
     << Fmt("%.3f", truth_ratio)
     << ") and against the truth rendered with the same seed (the error the parameters cause; "
        "see the image-error table).\n\n"
        "| run | enamel/dentin sigma_t, albedo within 10 % | the identified ones within 10 % | "
        "held-out rel. RMSE <= 1.5 x fitted | the same, vs truth render |\n"
        "|---|---|---|---|---|\n";
  for (const RunResult& r : runs) {
    bool ok = true;
    std::string worst;
    for (const char* g : {"enamel.sigma_t", "enamel.albedo", "dentin.sigma_t", "dentin.albedo"}) {
      const double e = Lookup(r.final_error, g);
      if (!(e <= 0.10)) {
        ok = false;
        worst += std::string(worst.empty() ? "" : ", ") + g + " " + Fmt("%.3f", e);
      }
    }
    int identified = 0, within = 0;
    std::string misses;
    for (size_t k = 0; k < cov.parameters.size(); ++k) {
      const std::string& name = cov.names[k];
      const bool medium =
          name.find("sigma_t") != std::string::npos || name.find("albedo") != std::string::npos;
      if (!medium || !std::isfinite(cov.standard_error[k])) continue;
      const double e = ScalarError(r, c, cov.parameters[k]);
      ++identified;
      if (e <= 0.10) {
        ++within;
      } else {
        misses += (misses.empty() ? "" : ", ") + name + " " + Fmt("%.3f", e);
      }
    }
    const double ratio = r.images.held.Relative() / r.images.fitted.Relative();
    const double model_ratio = ModelRatio(r.images);
    md << "| " << r.label << " | " << (ok ? "yes" : "no (" + worst + ")") << " | "
       << (within == identified ? "yes" : "no") << " (" << within << " / " << identified
       << (misses.empty() ? "" : "; " + misses) << ") | " << (ratio <= 1.5 ? "yes" : "no") << " ("
       << Fmt("%.3f", ratio) << ") | "
       << (std::isfinite(model_ratio)
               ? std::string(model_ratio <= 1.5 ? "yes" : "no") + " (" + Fmt("%.3f", model_ratio) +
                     ")"
               : "not resolved (fitted " + FormatModelError(r.images.fitted) + ", held-out " +
                     FormatModelError(r.images.held) + ")")
       << " |\n";
  }
  md << "\n";
  return md.str();
}

std::string Now() {
  const std::time_t t = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof(buf), "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&t));
  return buf;
}

struct StartRuns {
  std::string start;
  std::vector<RunResult> runs;
};

int Fail(const std::string& message) {
  std::fprintf(stderr, "recovery_study: %s\n", message.c_str());
  return 1;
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
     << ImageErrorTable(rows) << "\nWall time: "
     << Fmt("%.1f", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count())
     << " s.\n";
  if (!MakeDirectories(out, &error) || !WriteFileAtomic(out + "/EVALUATION.md", md.str(), &error)) {
    return Fail(error);
  }
  std::printf("%s", md.str().c_str());
  return 0;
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
  if (cfg.fit_spp < 1 || cfg.gn_spp < 1) return Fail("--fit_spp and --gn_spp must be >= 1");
  const std::string out = FLAGS_out;
  if (!FLAGS_evaluate.empty()) return EvaluateRuns(command, cfg, out);
  std::string error;
  if (!MakeDirectories(out, &error)) return Fail(error);
  const std::string date = Now();
  std::ostringstream md;
  md << "# Recovery study\n\nWritten by `recovery_study` on " << date
     << ". Every figure below comes from the runs of this one invocation:\n\n    " << command
     << "\n\nMode: " << (cfg.quick ? "--quick (reduced; see each section)" : "full") << ". "
     << "Render threads: " << (cfg.threads > 0 ? std::to_string(cfg.threads) : "all cores") << " ("
     << std::thread::hardware_concurrency() << " hardware threads).\n\n";

  // ---- (a) The single incisor.
  SyntheticCaptureOptions so;
  so.teeth = 1;
  so.seed = FLAGS_seed;
  so.spp = cfg.photo_spp;
  int fitted_lights = 9;
  if (cfg.quick) {
    so.cameras = 1;
    so.lights = 4;
    so.width = 32;
    so.height = 24;
    so.tooth_rings = so.tooth_segments = 24;
    so.max_depth = 32;
    fitted_lights = 3;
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
  Capture single;
  if (!MakeCapture("single incisor", so, fitted_lights, cfg, out + "/single/capture", &single,
                   &error)) {
    return Fail(error);
  }
  // The truth has a surface absorption layer (synthetic_capture.h), so the study fits it too.
  FitGroups groups;  // enamel, dentin, shape
  groups.surface = true;
  std::vector<StartRuns> starts;
  std::vector<std::string> start_names = {"literature"};
  if (!cfg.quick && FLAGS_grid_start) start_names.push_back("grid");
  EvaluationTiming timing;
  const ImageErrors truth_images =
      EvaluateImages(single, single.truth_physical, cfg, &single.truth_renders);
  std::string grid_note;
  for (const std::string& start_name : start_names) {
    Scene start = single.scene;
    if (start_name == "grid") {
      Scene working;
      if (!DownsampleScene(start, cfg.downsample, &working, &error)) return Fail(error);
      GridSearchOptions go;
      go.threads = cfg.threads;
      GridSearchResult gr;
      if (!GridSearchInitialization(working, go, &gr, &error)) return Fail(error);
      ApplyGridSearchResult(gr, &start);
      grid_note = "Grid search: " + std::to_string(gr.points) + " points in " +
                  Fmt("%.1f", gr.seconds) + " s (not part of the optimisers' budgets).";
    } else {
      Scene working;
      if (!DownsampleScene(start, cfg.downsample, &working, &error)) return Fail(error);
      SceneEvaluatorOptions eo;
      eo.render.spp = cfg.fit_spp;
      eo.render.threads = cfg.threads;
      SceneEvaluator evaluator(working, eo);
      evaluator.set_normaliser(std::max(1.0, evaluator.CountValid(single.training)));
      timing = TimeEvaluation(&evaluator, single);
    }
    StartRuns sr;
    sr.start = start_name;
    for (const std::string& opt : start_name == "grid" ? kGridOptimizers : kOptimizers) {
      RunResult r;
      r.label = opt;
      if (!RunFit(single, start, opt, groups, cfg.budget, timing, cfg,
                  out + "/single/" + start_name + "_" + opt, &r, &error)) {
        return Fail(error);
      }
      sr.runs.push_back(std::move(r));
    }
    starts.push_back(std::move(sr));
  }
  for (const StartRuns& sr : starts) {
    std::vector<ConvergenceSeries> series;
    for (const RunResult& r : sr.runs) series.push_back(SeriesOf(r));
    const std::string plot = "convergence_" + sr.start + ".png";
    if (!WriteConvergencePlot(out + "/" + plot, series, &error)) return Fail(error);
    md << "## (a) Single incisor, " << sr.start << " start\n\nCommand: `" << command << "` ("
       << date << ")\n\nCapture: " << single.description << " (`" << single.dir
       << "`). Fitted groups: " << groups.ToString() << ".\n\n";
    if (sr.start == "grid") md << grid_note << "\n\n";
    md << OptimiserSection(single, sr.runs, timing, truth_images, cfg, plot);
  }

  // ---- Control: Adam and Gauss–Newton from the literature start but with the truth's phase
  // functions (held, as in every run), at the full budget: the difference to the
  // literature-start runs is the bias that the phase mismatch causes in the fitted parameters.
  std::vector<RunResult> checked_runs = starts[0].runs;
  {
    Scene phase_known = single.scene;
    const ParameterLayout layout = LayoutOf(phase_known);
    std::vector<double> x = PackParameters(phase_known, layout);
    for (int i = 0; i < layout.size(); ++i) {
      const ParameterKind k = layout.kind(i);
      if (k == ParameterKind::kBeta || k == ParameterKind::kG) x[i] = single.truth_physical[i];
    }
    UnpackParameters(x, layout, &phase_known);
    for (const std::string opt : {"adam", "gauss_newton"}) {
      RunResult control;
      control.label = opt + ", phase known";
      if (!RunFit(single, phase_known, opt, groups, cfg.budget, timing, cfg,
                  out + "/single/control_phase_known_" + opt, &control, &error)) {
        return Fail(error);
      }
      checked_runs.push_back(std::move(control));
    }
  }

  // ---- Fig. 9 ablation: Gauss–Newton, literature start, growing sets of fitted groups.
  md << "## Fig. 9 ablation (single incisor, Gauss-Newton, literature start)\n\nCommand: `"
     << command << "` (" << date << ")\n\n";
  if (cfg.quick) {
    md << "*Quick mode: shortened ablation, " << cfg.ablation_budget
       << " s per run; the differences are dominated by the short budget.*\n\n";
  }
  md << "Each row is its own fit of " << cfg.ablation_budget
     << " s wall clock; image errors at the final parameters as above ('vs truth render': the "
        "error the parameters cause, without the Monte Carlo floor).\n\n"
     << "| fitted groups | iterations | fitted rel. RMSE | held-out RMSE | held-out rel. RMSE | "
        "fitted rel., vs truth render | held-out rel., vs truth render |\n"
        "|---|---|---|---|---|---|---|\n";
  {
    FitGroups a, b, cg;
    a.dentin = a.shape = false;
    cg.surface = true;
    const std::vector<std::pair<std::string, FitGroups>> ablation = {
        {"enamel", a}, {"enamel_dentin", b}, {"enamel_dentin_surface", cg}};
    for (const auto& [name, g] : ablation) {
      RunResult r;
      r.label = name;
      if (!RunFit(single, single.scene, "gauss_newton", g, cfg.ablation_budget, timing, cfg,
                  out + "/ablation/" + name, &r, &error)) {
        return Fail(error);
      }
      md << "| " << g.ToString() << " | " << r.iterations << " | "
         << Fmt("%.4f", r.images.fitted.Relative()) << " | " << Fmt("%.5f", r.images.held.Rmse())
         << " | " << Fmt("%.4f", r.images.held.Relative()) << " | "
         << FormatModelError(r.images.fitted) << " | " << FormatModelError(r.images.held) << " |\n";
    }
    md << "\n";
  }

  // ---- (b) The 14-tooth jaw.
  md << "## (b) 14-tooth jaw\n\nCommand: `" << command << "` (" << date << ")\n\n";
  if (cfg.quick || !FLAGS_jaw) {
    md << "Skipped in this run (" << (cfg.quick ? "--quick" : "--nojaw") << "): no figures.\n\n";
  } else {
    // Smaller photos at fewer spp than the incisor's: a jaw photo costs about 15 times as
    // much to render (every pixel sees a tooth, the gums or the cavity).
    StudyConfig jaw_cfg = cfg;
    jaw_cfg.photo_spp = FLAGS_jaw_photo_spp;
    jaw_cfg.eval_spp = std::max(1, FLAGS_jaw_photo_spp / 4);
    SyntheticCaptureOptions jo;
    jo.teeth = 14;
    jo.seed = FLAGS_seed;
    jo.spp = jaw_cfg.photo_spp;
    jo.cameras = 3;
    jo.lights = 14;
    jo.width = 96;
    jo.height = 72;
    Capture jaw;
    if (!MakeCapture("jaw", jo, 9, jaw_cfg, out + "/jaw/capture", &jaw, &error)) {
      return Fail(error);
    }
    Scene working;
    if (!DownsampleScene(jaw.scene, cfg.downsample, &working, &error)) return Fail(error);
    SceneEvaluatorOptions eo;
    eo.render.spp = cfg.fit_spp;
    eo.render.threads = cfg.threads;
    SceneEvaluator evaluator(working, eo);
    evaluator.set_normaliser(std::max(1.0, evaluator.CountValid(jaw.training)));
    const EvaluationTiming jaw_timing = TimeEvaluation(&evaluator, jaw);
    const ImageErrors jaw_truth =
        EvaluateImages(jaw, jaw.truth_physical, jaw_cfg, &jaw.truth_renders);
    std::vector<RunResult> runs;
    for (const std::string& opt : kOptimizers) {
      RunResult r;
      r.label = opt;
      if (!RunFit(jaw, jaw.scene, opt, groups, cfg.budget, jaw_timing, jaw_cfg,
                  out + "/jaw/literature_" + opt, &r, &error)) {
        return Fail(error);
      }
      runs.push_back(std::move(r));
    }
    std::vector<ConvergenceSeries> series;
    for (const RunResult& r : runs) series.push_back(SeriesOf(r));
    if (!WriteConvergencePlot(out + "/convergence_jaw.png", series, &error)) {
      return Fail(error);
    }
    md << "Capture: " << jaw.description << " (`" << jaw.dir
       << "`); every tooth has its own parameters, fitted jointly; medians pool all teeth.\n\n"
       << OptimiserSection(jaw, runs, jaw_timing, jaw_truth, jaw_cfg, "convergence_jaw.png");
  }

  // ---- Standard errors: this capture, and the same tooth under the frontal rig (lights on
  // the frontal hemisphere, grey backdrop), whose photos the analysis renders at 1 spp only
  // (it reads their masks, not their pixels).
  const int jacobian_spp = cfg.quick ? 16 : 128;
  ParameterCovariance fit_res, frontal_res;
  if (!AnalyseIdentifiability(single, groups, cfg.downsample, jacobian_spp, cfg, &fit_res,
                              &error)) {
    return Fail(error);
  }
  {
    SyntheticCaptureOptions fo = so;
    fo.full_sphere_lights = false;
    fo.backdrop = true;
    Capture frontal;
    if (!MakeCapture("single incisor, frontal rig", fo, fitted_lights, cfg,
                     out + "/single/capture_frontal_rig", &frontal, &error, 1) ||
        !AnalyseIdentifiability(frontal, groups, cfg.downsample, jacobian_spp, cfg, &frontal_res,
                                &error)) {
      return Fail(error);
    }
  }
  md << "## Acceptance checks (single incisor, literature start)\n\nCommand: `" << command << "` ("
     << date << ")\n\n"
     << "The last two rows are the control runs: Adam and Gauss-Newton from the literature "
        "start with the true phase functions given (the same "
     << cfg.budget << " s budget).\n\n"
     << AcceptanceSection(single, checked_runs, fit_res,
                          truth_images.held.Relative() / truth_images.fitted.Relative(), cfg.quick);
  md << "## Identifiability\n\nCommand: `" << command << "` (" << date << ")\n\n"
     << IdentifiabilitySection(single, checked_runs, fit_res, frontal_res, jacobian_spp, cfg);

  md << "---\nTotal wall time of this invocation: " << Fmt("%.1f", elapsed()) << " s.\n";
  if (!WriteFileAtomic(out + "/RESULTS.md", md.str(), &error)) return Fail(error);
  std::printf("recovery_study: wrote %s/RESULTS.md in %.1f s\n", out.c_str(), elapsed());
  return 0;
}

}  // namespace
}  // namespace ivory

int main(int argc, char** argv) {
  std::string command = "recovery_study";
  for (int i = 1; i < argc; ++i) command += std::string(" ") + argv[i];
  gflags::SetUsageMessage(
      "recovery_study --out=DIR [--quick] [--budget_seconds=S]: the recovery study of issue 6; "
      "writes DIR/RESULTS.md, DIR/convergence_{literature,grid,jaw}.png and the runs' solver "
      "outputs.\n  recovery_study --evaluate=RUN_DIR,... --capture=DIR --out=DIR "
      "[--eval_spp=N]: image errors of finished runs (their fit.json) against that capture.");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  FLAGS_logtostderr = true;
  google::InitGoogleLogging(argv[0]);
  return ivory::Main(command);
}
