// The recovery study's shared data: its settings (StudyConfig), a synthetic capture with its
// truth (Capture), image-error sums (ImageSums, ImageErrors) and one optimiser run's outcome
// (RunResult), which the runs, evaluation and report files pass between them.
#ifndef IVORY_BENCH_STUDY_STUDY_TYPES_H_
#define IVORY_BENCH_STUDY_STUDY_TYPES_H_

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "data/scene.h"
#include "model/rgb.h"
#include "solver/convergence_log.h"

namespace ivory::study {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A figure of the report; "n/a" for a figure that was not measured (NaN) or diverged.
inline std::string Fmt(const char* format, double v) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

// The study's settings after the flags' defaults were resolved (full or --quick mode).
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

}  // namespace ivory::study

#endif  // IVORY_BENCH_STUDY_STUDY_TYPES_H_
