// The recovery study's runs: synthetic captures with their fitted/held-out split, the timing
// of one evaluation that sizes the runs, and the optimiser runs themselves (RunFit).
#ifndef IVORY_BENCH_STUDY_STUDY_RUNS_H_
#define IVORY_BENCH_STUDY_STUDY_RUNS_H_

#include <string>
#include <vector>

#include "bench/study/study_types.h"
#include "data/scene.h"
#include "data/synthetic_capture.h"
#include "solver/photo_problem.h"
#include "solver/scene_evaluator.h"

namespace ivory::study {

// The study's split: the "right" camera and the lights from `fitted_lights` on are held out.
void SplitPhotos(int fitted_lights, Capture* c);

// Photos at `photo_spp` (0: cfg.photo_spp); an analysis that does not read the photos' pixels
// (the standard errors) can take 1.
bool MakeCapture(const std::string& name, const SyntheticCaptureOptions& o, int fitted_lights,
                 const StudyConfig& cfg, const std::string& dir, Capture* c, std::string* error,
                 int photo_spp = 0);

struct EvaluationTiming {
  double image = 0, gradient = 0, holdout = 0, wall = 0;
  // Expected seconds per Adam iteration: one evaluation plus the amortised held-out pass.
  double PerIteration(const StudyConfig& cfg) const {
    return wall + (cfg.holdout_every > 0 ? holdout / cfg.holdout_every : 0.0);
  }
};

// Where an iteration's time goes at the evaluator's current parameters: the median of three
// repetitions (per component), since the machine may be shared and one slow repetition should
// not set the breakdown.
EvaluationTiming TimeEvaluation(SceneEvaluator* evaluator, const Capture& c);

// TimeEvaluation at `start` as the runs see it: at 1/cfg.downsample resolution and fit_spp.
bool TimeStartPoint(const Capture& c, const Scene& start, const StudyConfig& cfg,
                    EvaluationTiming* timing, std::string* error);

// Runs `optimizer` from `start` until the budget is spent, writes its outputs to `dir` and
// evaluates its final parameters (parameter errors, image errors: EvaluateImages). A Ceres line
// search that stops early (its tolerances, or a line search that finds no decrease on the
// frozen-seed Monte Carlo loss) is restarted from where it stopped with fresh seeds, so every
// optimiser gets the whole budget.
bool RunFit(const Capture& c, const Scene& start, const std::string& optimizer,
            const FitGroups& groups, double budget, const EvaluationTiming& timing,
            const StudyConfig& cfg, const std::string& dir, RunResult* r, std::string* error);

// RunFit for each of `optimizers` in turn, labelled by name, into dir_prefix + name.
bool RunOptimizers(const Capture& c, const Scene& start, const std::vector<std::string>& optimizers,
                   const FitGroups& groups, double budget, const EvaluationTiming& timing,
                   const StudyConfig& cfg, const std::string& dir_prefix,
                   std::vector<RunResult>* runs, std::string* error);

}  // namespace ivory::study

#endif  // IVORY_BENCH_STUDY_STUDY_RUNS_H_
