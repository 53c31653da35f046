// The study's report: see study_report.h.
#include "bench/study/study_report.h"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench/study/study_evaluation.h"
#include "solver/convergence_plot.h"

namespace ivory::study {
namespace {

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

// The parameter groups of the runs' final errors, in order of first appearance.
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

// m[k], or NaN (shown "n/a") where a run has no such group.
double Lookup(const std::map<std::string, double>& m, const std::string& k) {
  auto it = m.find(k);
  return it == m.end() ? kNaN : it->second;
}

std::string FormatRelativeError(double e) {
  return std::isfinite(e) ? Fmt("%.4f", e) : std::string("not identified");
}

// Why the standard errors come out as they do, and what would change them: the physics, not
// the numbers, so the same text for every capture.
std::string IdentifiabilityDiscussion() {
  return "**Why, and what would make a parameter identifiable (the model's physics; the numbers "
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
}

}  // namespace

std::string Now() {
  const std::time_t t = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof(buf), "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&t));
  return buf;
}

std::string CommandLine(const std::string& command, const std::string& date) {
  return "Command: `" + command + "` (" + date + ")\n\n";
}

std::string ReportHeader(const std::string& command, const std::string& date,
                         const StudyConfig& cfg) {
  std::ostringstream md;
  md << "# Recovery study\n\nWritten by `recovery_study` on " << date
     << ". Every figure below comes from the runs of this one invocation:\n\n    " << command
     << "\n\nMode: " << (cfg.quick ? "--quick (reduced; see each section)" : "full") << ". "
     << "Render threads: " << (cfg.threads > 0 ? std::to_string(cfg.threads) : "all cores") << " ("
     << std::thread::hardware_concurrency() << " hardware threads).\n\n";
  return md.str();
}

bool WriteRunsPlot(const std::string& path, const std::vector<RunResult>& runs,
                   std::string* error) {
  std::vector<ConvergenceSeries> series;
  for (const RunResult& r : runs) series.push_back(SeriesOf(r));
  return WriteConvergencePlot(path, series, error);
}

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

std::string AblationHeader(const std::string& command, const std::string& date,
                           const StudyConfig& cfg) {
  std::ostringstream md;
  md << "## Fig. 9 ablation (single incisor, Gauss-Newton, literature start)\n\n"
     << CommandLine(command, date);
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
  return md.str();
}

std::string AblationRow(const FitGroups& groups, const RunResult& r) {
  std::ostringstream md;
  md << "| " << groups.ToString() << " | " << r.iterations << " | "
     << Fmt("%.4f", r.images.fitted.Relative()) << " | " << Fmt("%.5f", r.images.held.Rmse())
     << " | " << Fmt("%.4f", r.images.held.Relative()) << " | " << FormatModelError(r.images.fitted)
     << " | " << FormatModelError(r.images.held) << " |\n";
  return md.str();
}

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
  md << IdentifiabilityDiscussion();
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

}  // namespace ivory::study
