// The study's runs: see study_runs.h.
#include "bench/study/study_runs.h"

#include <glog/logging.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "bench/study/study_evaluation.h"
#include "data/downsample.h"
#include "data/file_util.h"
#include "data/image.h"
#include "data/scene_parameters.h"
#include "render/renderer.h"
#include "solver/fit_report.h"
#include "solver/fit_session.h"

namespace ivory::study {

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

bool MakeCapture(const std::string& name, const SyntheticCaptureOptions& o, int fitted_lights,
                 const StudyConfig& cfg, const std::string& dir, Capture* c, std::string* error,
                 int photo_spp) {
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

namespace {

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

}  // namespace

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

bool TimeStartPoint(const Capture& c, const Scene& start, const StudyConfig& cfg,
                    EvaluationTiming* timing, std::string* error) {
  Scene working;
  if (!DownsampleScene(start, cfg.downsample, &working, error)) return false;
  SceneEvaluatorOptions eo;
  eo.render.spp = cfg.fit_spp;
  eo.render.threads = cfg.threads;
  SceneEvaluator evaluator(working, eo);
  evaluator.set_normaliser(std::max(1.0, evaluator.CountValid(c.training)));
  *timing = TimeEvaluation(&evaluator, c);
  return true;
}

namespace {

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

}  // namespace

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

bool RunOptimizers(const Capture& c, const Scene& start, const std::vector<std::string>& optimizers,
                   const FitGroups& groups, double budget, const EvaluationTiming& timing,
                   const StudyConfig& cfg, const std::string& dir_prefix,
                   std::vector<RunResult>* runs, std::string* error) {
  for (const std::string& opt : optimizers) {
    RunResult r;
    r.label = opt;
    if (!RunFit(c, start, opt, groups, budget, timing, cfg, dir_prefix + opt, &r, error)) {
      return false;
    }
    runs->push_back(std::move(r));
  }
  return true;
}

}  // namespace ivory::study
