// What a person reads after a fit: a fixed-width table of the free parameters (physical values:
// initial, final and, for synthetic captures, the truth and the error) and a per-group summary.
#ifndef IVORY_SOLVER_FIT_REPORT_H_
#define IVORY_SOLVER_FIT_REPORT_H_

#include <map>
#include <string>
#include <vector>

#include "model/parameter_layout.h"

namespace ivory {

// The group of a layout name: every "[i]" index removed, and the "teeth." prefix too, so that
// one group pools a quantity over all teeth and channels (and texels):
//   "teeth[0].enamel.sigma_t[1]"                 -> "enamel.sigma_t"
//   "teeth[3].surface.absorption_texture[12][1]" -> "surface.absorption_texture"
//   "teeth[0].dentin_weights[2]"                 -> "dentin_weights"
//   "gums[0].medium.albedo[0]"                   -> "gums.medium.albedo"
//   "diffuse[1].albedo[2]"                       -> "diffuse.albedo"
std::string ParameterGroup(const std::string& layout_name);

// The error of one scalar against the truth: |value - truth| / |truth|, except for dentin
// weights (ParameterKind::kBlendWeight), whose truth is often 0: |value - truth|. A zero truth
// of another kind gives 0 when matched exactly and +infinity otherwise.
double ParameterError(ParameterKind kind, double value, double truth);

// Initial, final and (when `truth` is not null) true values with ParameterError, one row per
// free scalar in layout order, then, with a truth, one row per group (in order of first
// appearance): count, median and maximum error. `free` has one entry per scalar, or is empty
// (every scalar free). Every vector has layout.size() entries (checked).
std::string FormatFitReport(const ParameterLayout& layout, const std::vector<double>& initial,
                            const std::vector<double>& final_values,
                            const std::vector<double>* truth, const std::vector<bool>& free);

// Median ParameterError per group over the free scalars, e.g. {"enamel.sigma_t": 0.03, ...}
// (the recovery study's measure). An even count takes the mean of the two middle errors; NaN
// errors (a NaN value) are left out, and a group with nothing else gets NaN. `free` as above.
std::map<std::string, double> MedianRelativeErrorByGroup(const ParameterLayout& layout,
                                                         const std::vector<double>& values,
                                                         const std::vector<double>& truth,
                                                         const std::vector<bool>& free);

}  // namespace ivory

#endif  // IVORY_SOLVER_FIT_REPORT_H_
