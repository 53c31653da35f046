// The recovery study's report: the markdown of RESULTS.md (its header, tables and sections) and
// the convergence plots, from the runs' results and the evaluation's measures.
#ifndef IVORY_BENCH_STUDY_STUDY_REPORT_H_
#define IVORY_BENCH_STUDY_STUDY_REPORT_H_

#include <string>
#include <utility>
#include <vector>

#include "bench/study/study_runs.h"
#include "bench/study/study_types.h"
#include "solver/parameter_covariance.h"
#include "solver/photo_problem.h"

namespace ivory::study {

// The date every section of one report names, UTC.
std::string Now();

// "Command: `command` (date)", the line that ties a section to the invocation that made it.
std::string CommandLine(const std::string& command, const std::string& date);

// The top of RESULTS.md: the command line, the mode and the render threads.
std::string ReportHeader(const std::string& command, const std::string& date,
                         const StudyConfig& cfg);

// The plot of the runs' training and held-out losses at `path`.
bool WriteRunsPlot(const std::string& path, const std::vector<RunResult>& runs, std::string* error);

// The image-error table, one row per (label, errors).
std::string ImageErrorTable(const std::vector<std::pair<std::string, ImageErrors>>& rows);

// The markdown of one start of one capture: parameter, image and timing tables.
std::string OptimiserSection(const Capture& c, const std::vector<RunResult>& runs,
                             const EvaluationTiming& timing, const ImageErrors& truth_images,
                             const StudyConfig& cfg, const std::string& plot);

// The Fig. 9 ablation's introduction and table head; AblationRow adds each fit's row.
std::string AblationHeader(const std::string& command, const std::string& date,
                           const StudyConfig& cfg);
std::string AblationRow(const FitGroups& groups, const RunResult& r);

// Per free scalar: the standard errors the photos allow (this capture, and the frontal rig),
// and each optimiser's final relative error.
std::string IdentifiabilitySection(const Capture& c, const std::vector<RunResult>& runs,
                                   const ParameterCovariance& fit_res,
                                   const ParameterCovariance& frontal, int jacobian_spp,
                                   const StudyConfig& cfg);

// The acceptance criteria of issue 6 per run, as stated and restricted to what the photos
// identify; `truth_ratio`: the truth's own held-out / fitted relative RMSE.
std::string AcceptanceSection(const Capture& c, const std::vector<RunResult>& runs,
                              const ParameterCovariance& cov, double truth_ratio, bool quick);

}  // namespace ivory::study

#endif  // IVORY_BENCH_STUDY_STUDY_REPORT_H_
