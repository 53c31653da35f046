// The recovery study's measures of a result against the truth: image errors of renders at the
// final parameters (with the photos' and renders' noise taken out), the dentin surface distance,
// per-scalar errors, and the standard errors the photos allow (identifiability).
#ifndef IVORY_BENCH_STUDY_STUDY_EVALUATION_H_
#define IVORY_BENCH_STUDY_STUDY_EVALUATION_H_

#include <array>
#include <string>
#include <vector>

#include "bench/study/study_types.h"
#include "data/scene.h"
#include "model/parameter_layout.h"
#include "model/rgb.h"
#include "solver/parameter_covariance.h"
#include "solver/photo_problem.h"

namespace ivory::study {

// "E (floor F)": the error the parameters cause and its noise floor.
std::string FormatModelError(const ImageSums& s);

// Held-out over fitted error the parameters cause; NaN when either is below its noise floor.
double ModelRatio(const ImageErrors& e);

// ModelRatio, or "below the noise floor".
std::string FormatModelRatio(const ImageErrors& e);

// Renders the photos of `capture` at full resolution from `physical`, twice at eval_spp / 2
// with two fixed seeds, and compares their mean with the photos and each render with the
// truth's render of the same seed (c.truth_renders); `record_truth` (rendering the truth
// itself) receives the renders instead, to become c.truth_renders.
ImageErrors EvaluateImages(const Capture& c, const std::vector<double>& physical,
                           const StudyConfig& cfg,
                           std::vector<std::array<std::vector<Rgb>, 2>>* record_truth = nullptr);

// Mean distance (mm) between the recovered and the true dentin surfaces, vertex to
// corresponding vertex of the blend shape B0 + Σ c_k (B_k − B0), averaged over teeth.
double DentinSurfaceDistance(const Scene& scene, const ParameterLayout& layout,
                             const std::vector<double>& a, const std::vector<double>& b);

// The standard errors of ParameterCovariance at the truth, for the fitted photos of `c` at
// 1/downsample resolution and the free parameters of `groups`.
bool AnalyseIdentifiability(const Capture& c, const FitGroups& groups, int downsample,
                            int jacobian_spp, const StudyConfig& cfg, ParameterCovariance* out,
                            std::string* error);

// |x - x*| / |x*| of scalar i of a run's final values (absolute where the truth is 0).
double ScalarError(const RunResult& r, const Capture& c, int i);

}  // namespace ivory::study

#endif  // IVORY_BENCH_STUDY_STUDY_EVALUATION_H_
