// The robustness suite of issue 14: synthetic problems that no default was tuned on, each solved
// by `ivory_solve` with its default settings, and judged as a user would judge the result:
//   * the held-out image error (the error the parameters cause on the held-out photos, as the
//     recovery study measures it) must end below the start's;
//   * no iterate may leave the admissible set (every row of convergence.csv has the dentin
//     inside the enamel) and fit.json must load (the scene validator's own test);
//   * per case: the median parameter error per group against the truth, and how many of the
//     fitted scalars the photos identify (`ivory_solve --standard_errors` at the fit).
// Writes OUT/ROBUSTNESS.md (the table) and exits 1 when a case fails. --quick runs a small
// subset at tiny sizes: the CTest that keeps the suite and the defaults honest.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "data/file_util.h"
#include "data/image.h"
#include "data/scene.h"
#include "data/scene_parameters.h"
#include "data/synthetic_capture.h"
#include "data/tooth_geometry.h"
#include "model/parameter_transforms.h"
#include "render/renderer.h"
#include "solver/convergence_log.h"
#include "solver/dentin_admissibility.h"
#include "solver/fit_report.h"
#include "solver/photo_problem.h"
#include "solver/scene_evaluator.h"
#include "tests/test_scenes.h"

DEFINE_string(out, "", "Output folder: one sub-folder per case and ROBUSTNESS.md.");
DEFINE_string(solve, IVORY_SOLVE_PATH, "The ivory_solve binary to run.");
DEFINE_string(cases, "all", "Comma-separated case names, or 'all'.");
DEFINE_bool(quick, false, "A small subset at tiny sizes (the CTest).");
DEFINE_int32(threads, 0, "Render threads (0: every core).");
DEFINE_bool(standard_errors, true, "Count the identified scalars at each fit (costs a minute).");
DEFINE_int32(photo_spp, 256, "Samples per pixel of the photos (rendered from the truth).");
DEFINE_string(solve_flags, "",
              "Extra flags for every ivory_solve run (to compare settings against the defaults, "
              "e.g. --optimizer=adam).");
DEFINE_int32(eval_spp, 1024,
             "Samples per pixel of the held-out image-error renders (two renders of half each).");
DEFINE_bool(judge_only, false,
            "Judge the captures and fits already in --out (a previous run's) without solving.");

namespace ivory {
namespace {

// ---- The cases.

enum class Geometry { kBall, kEllipsoid, kIncisor, kCanine, kMolar, kJaw };

struct MediaPair {
  Medium enamel, dentin;
};

struct SuiteCase {
  std::string name;
  Geometry geometry = Geometry::kBall;
  bool transillumination = false;
  // Truth and start media of the balls and ellipsoids (teeth use ivory_synth's literature start
  // and perturbed truth unless `override_media`).
  bool override_media = false;
  MediaPair truth, start;
  // Start = truth with σt x (1 + p) and 1 − α x (1 − p) (0: the start above / the literature).
  double perturb_start = 0;
  std::string fit;     // --fit ("": ivory_solve's default)
  std::string init;    // --init ("": default)
  int iterations = 0;  // 0: ivory_solve's default
  std::string what;    // one line for the table
};

Medium SingleLobe(const Rgb& sigma_t, const Rgb& albedo, double g = 0.4) {
  Medium m;
  m.sigma_t = sigma_t;
  m.albedo = albedo;
  m.phase.beta = Rgb::Constant(1.0);  // one HG lobe (Cycles renders one per closure)
  m.phase.g1 = Rgb::Constant(g);
  m.phase.g2 = Rgb::Constant(0.0);
  return m;
}

std::vector<SuiteCase> AllCases() {
  std::vector<SuiteCase> cases;
  // The two-region ball, its start, and its frontal rig (the report that opened issue 14).
  SuiteCase ball;
  ball.name = "ball_frontal";
  ball.override_media = true;
  ball.truth = {SingleLobe(Rgb(0.7, 0.9, 1.2), Rgb(0.98, 0.96, 0.93)),
                SingleLobe(Rgb(3, 3.5, 4), Rgb(0.93, 0.85, 0.7))};
  ball.start = {SingleLobe(Rgb::Constant(1.2), Rgb::Constant(0.9)),
                SingleLobe(Rgb::Constant(2.0), Rgb::Constant(0.8))};
  ball.what = "two-region ball, the issue's media and start, frontal lights";
  cases.push_back(ball);
  SuiteCase no_shape = ball;
  no_shape.name = "ball_no_shape";
  no_shape.fit = "enamel,dentin";
  no_shape.what = "as ball_frontal, --fit=enamel,dentin (the issue's second run)";
  cases.push_back(no_shape);
  SuiteCase trans = ball;
  trans.name = "ball_transillumination";
  trans.transillumination = true;
  trans.what = "as ball_frontal, lights on the whole sphere";
  cases.push_back(trans);
  SuiteCase dense;
  dense.name = "ellipsoid_dense";
  dense.geometry = Geometry::kEllipsoid;
  dense.override_media = true;
  dense.truth = {SingleLobe(Rgb(4, 5, 6), Rgb(0.8, 0.75, 0.6), 0.9),
                 SingleLobe(Rgb(6, 7, 8), Rgb(0.7, 0.65, 0.6), 0.9)};
  dense.perturb_start = 0.5;
  dense.what = "ellipsoid, dense and dark (σt 4-8, α 0.6-0.8, g 0.9), start +50 %";
  cases.push_back(dense);
  SuiteCase thin = dense;
  thin.name = "ellipsoid_thin";
  thin.truth = {SingleLobe(Rgb(0.5, 0.6, 0.7), Rgb(0.99, 0.98, 0.97), 0.0),
                SingleLobe(Rgb(1.5, 1.8, 2.0), Rgb(0.95, 0.9, 0.85), 0.0)};
  thin.perturb_start = -0.5;
  thin.what = "ellipsoid, thin and bright (σt 0.5-2, α 0.85-0.99, g 0), start -50 %";
  cases.push_back(thin);
  SuiteCase grid = ball;
  grid.name = "ball_grid_start";
  grid.truth = {SingleLobe(Rgb(1.5, 2, 2.5), Rgb(0.9, 0.85, 0.8), 0.7),
                SingleLobe(Rgb(2.5, 3, 3.5), Rgb(0.8, 0.7, 0.6), 0.7)};
  grid.init = "grid";
  grid.what = "two-region ball (σt 1.5-3.5, α 0.6-0.9, g 0.7), grid-search start";
  cases.push_back(grid);
  SuiteCase incisor;
  incisor.name = "incisor";
  incisor.geometry = Geometry::kIncisor;
  incisor.what =
      "ivory_synth incisor, literature start (the capture the old defaults were "
      "tuned on)";
  cases.push_back(incisor);
  SuiteCase surface = incisor;
  surface.name = "incisor_surface";
  surface.fit = "enamel,dentin,shape,surface";
  surface.what = "incisor, with the surface absorption layer";
  cases.push_back(surface);
  SuiteCase canine = incisor;
  canine.name = "canine_transillumination";
  canine.geometry = Geometry::kCanine;
  canine.transillumination = true;
  canine.what = "canine, literature start, lights on the whole sphere";
  cases.push_back(canine);
  SuiteCase molar = incisor;
  molar.name = "molar_perturbed";
  molar.geometry = Geometry::kMolar;
  molar.perturb_start = 0.5;
  molar.what = "first molar, start: truth +50 %";
  cases.push_back(molar);
  SuiteCase jaw = incisor;
  jaw.name = "jaw";
  jaw.geometry = Geometry::kJaw;
  jaw.iterations = 20;
  jaw.what = "14-tooth jaw, literature start, 20 iterations";
  cases.push_back(jaw);
  return cases;
}

// ---- Building a capture.

Medium Perturbed(const Medium& m, double p) {
  Medium out = m;
  for (int c = 0; c < 3; ++c) {
    out.sigma_t[c] = m.sigma_t[c] * (1 + p);
    out.albedo[c] = 1 - (1 - m.albedo[c]) * (1 - p);
  }
  return out;
}

void ReplaceToothGeometry(const SuiteCase& c, Tooth* tooth) {
  if (c.geometry == Geometry::kCanine || c.geometry == Geometry::kMolar) {
    const ToothShape shape =
        MakeTooth(c.geometry == Geometry::kCanine ? ToothType::kCanine : ToothType::kFirstMolar);
    tooth->enamel_mesh = shape.enamel;
    tooth->dentin_mesh = shape.dentin;
    tooth->dentin_modes.assign(shape.modes.begin(), shape.modes.end());
    return;
  }
  // Balls and ellipsoids at the crown's centre (where the rig aims).
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& p : tooth->enamel_mesh.positions) {
    if (p.y() < 0) {
      centre += p;
      ++n;
    }
  }
  centre /= std::max(1, n);
  const Eigen::Vector3d axes =
      c.geometry == Geometry::kBall ? Eigen::Vector3d(5, 5, 5) : Eigen::Vector3d(4.5, 5.5, 3.5);
  const double dentin_fraction = 0.56;  // the ball: 2.8 mm inside 5 mm
  TriangleMesh enamel = testing::MakeSphere(Eigen::Vector3d::Zero(), 1.0, 3);
  TriangleMesh dentin = enamel;
  for (auto& p : enamel.positions) p = centre + p.cwiseProduct(axes);
  for (auto& p : dentin.positions) p = centre + dentin_fraction * p.cwiseProduct(axes);
  tooth->enamel_mesh = enamel;
  tooth->dentin_mesh = dentin;
  tooth->dentin_modes = testing::StretchModes(dentin, 0.25, centre);
}

bool BuildCase(const SuiteCase& c, const std::string& dir, std::string* holdout_light,
               std::string* error) {
  SyntheticCaptureOptions o;
  o.teeth = c.geometry == Geometry::kJaw ? 14 : 1;
  o.cameras = 2;
  o.lights = 4;
  o.width = FLAGS_quick ? 24 : 48;
  o.height = FLAGS_quick ? 18 : 36;
  if (c.geometry == Geometry::kJaw) {
    o.width = FLAGS_quick ? 48 : 96;
    o.height = FLAGS_quick ? 18 : 36;
  }
  o.spp = FLAGS_photo_spp;
  o.seed = 11;
  o.max_depth = 64;
  o.tooth_rings = 24;
  o.tooth_segments = 24;
  o.full_sphere_lights = c.transillumination;
  o.backdrop = !c.transillumination;
  Scene capture, truth;
  if (!BuildSyntheticCapture(o, &capture, &truth, error)) return false;
  if (c.geometry != Geometry::kIncisor && c.geometry != Geometry::kJaw) {
    ReplaceToothGeometry(c, &capture.teeth[0]);
    ReplaceToothGeometry(c, &truth.teeth[0]);
  }
  for (size_t t = 0; t < truth.teeth.size(); ++t) {
    if (c.override_media) {
      truth.teeth[t].enamel = c.truth.enamel;
      truth.teeth[t].dentin = c.truth.dentin;
      capture.teeth[t].enamel = c.start.enamel;
      capture.teeth[t].dentin = c.start.dentin;
    }
    if (c.perturb_start != 0) {
      capture.teeth[t].enamel = Perturbed(truth.teeth[t].enamel, c.perturb_start);
      capture.teeth[t].dentin = Perturbed(truth.teeth[t].dentin, c.perturb_start);
    }
  }
  std::unique_ptr<Renderer> renderer = Renderer::Create(truth, error);
  if (!renderer) return false;
  if (!WriteSyntheticCapture(dir, capture, truth, error)) return false;
  for (size_t i = 0; i < truth.images.size(); ++i) {
    const Photo& photo = truth.images[i];
    RenderOptions ro;
    ro.spp = FLAGS_photo_spp;
    ro.max_depth = o.max_depth;
    ro.seed = PhotoRenderSeed(o.seed, i);
    ro.threads = FLAGS_threads;
    const Image image = renderer->Render(photo.camera_index, photo.light_index, ro);
    if (!WriteExr(ResolvePath(dir, photo.file), image, error)) return false;
  }
  *holdout_light = truth.lights.back().name;
  return true;
}

// ---- Judging a fit.

// The error the parameters cause on the held-out photos, as the recovery study measures it:
// the squared difference of the expected renders of the run and of the truth, estimated without
// bias as Σ (f₁ − t₁)(f₂ − t₂) from two renders at two fixed seeds (each pair shares its seed,
// which keeps the estimate's variance low), relative to Σ photo². A plain fixed-seed loss
// against the photos is biased by the render's own variance, which moves with the parameters:
// at 64 spp that bias was as large as the incisor's whole start-to-fit change.
struct HoldoutRenders {
  std::vector<std::array<std::vector<Rgb>, 2>> renders;  // per held-out photo, per seed
  std::vector<const Photo*> photos;
  Scene scene;  // keeps `photos` alive
};

bool RenderHoldout(const std::string& scene_path, const std::string& holdout_light,
                   HoldoutRenders* out, std::string* error) {
  if (!LoadScene(scene_path, SceneLoadOptions(), &out->scene, error)) return false;
  std::vector<int> holdout;
  for (size_t i = 0; i < out->scene.images.size(); ++i) {
    if (out->scene.images[i].light == holdout_light) holdout.push_back(static_cast<int>(i));
  }
  constexpr uint64_t kSeeds[2] = {987654321ULL, 987654323ULL};  // not the photos' seeds
  SceneEvaluatorOptions eo;
  eo.render.spp = std::max(1, FLAGS_eval_spp / 2);
  eo.render.threads = FLAGS_threads;
  SceneEvaluator evaluator(out->scene, eo);
  for (int i : holdout) {
    std::array<std::vector<Rgb>, 2> f;
    for (int k = 0; k < 2; ++k) {
      evaluator.set_seed(kSeeds[k]);
      f[k] = evaluator.EvaluatePhoto(i, false, true).rendered;
    }
    out->renders.push_back(std::move(f));
    out->photos.push_back(&out->scene.images[i]);
  }
  return true;
}

struct ModelError {
  double sq = NAN, sq_ref = NAN;  // Σ (f₁ − t₁)(f₂ − t₂) and Σ photo² (valid pixel-channels)
  // Start-to-fit: Σ of the per-pixel-channel differences of the two estimates and its
  // standard error (pixel-channels taken as independent).
  double change = NAN, change_se = NAN;
  double Relative() const { return std::sqrt(std::max(0.0, sq) / sq_ref); }
};

// Compares `start` and `fit` with `truth` (renders of the same held-out photos, same seeds).
ModelError CompareWithTruth(const HoldoutRenders& truth, const HoldoutRenders& start,
                            const HoldoutRenders& fit, ModelError* start_error) {
  ModelError e;
  e.sq = e.sq_ref = e.change = 0;
  start_error->sq = start_error->sq_ref = 0;
  double change_sq = 0, n = 0;
  for (size_t i = 0; i < truth.renders.size(); ++i) {
    const Photo& photo = *truth.photos[i];
    const auto& t = truth.renders[i];
    const auto& s = start.renders[i];
    const auto& f = fit.renders[i];
    CHECK(s[0].size() == t[0].size() && f[0].size() == t[0].size()) << "same held-out photos";
    for (size_t p = 0; p < t[0].size(); ++p) {
      if (!photo.mask.pixels.empty() && photo.mask.pixels[p] == 0) continue;
      for (int ch = 0; ch < 3; ++ch) {
        const double ref = photo.image.pixels[3 * p + ch];
        const double mf = (f[0][p][ch] - t[0][p][ch]) * (f[1][p][ch] - t[1][p][ch]);
        const double ms = (s[0][p][ch] - t[0][p][ch]) * (s[1][p][ch] - t[1][p][ch]);
        e.sq += mf;
        start_error->sq += ms;
        e.sq_ref += ref * ref;
        e.change += mf - ms;
        change_sq += (mf - ms) * (mf - ms);
        n += 1;
      }
    }
  }
  start_error->sq_ref = e.sq_ref;
  e.change_se = n > 1 ? std::sqrt(std::max(0.0, change_sq - e.change * e.change / n)) : NAN;
  return e;
}

struct CaseResult {
  bool solved = false, loads = false, admissible_iterates = true;
  int iterates = 0;
  ModelError start_error, fit_error;
  std::map<std::string, double> median_error, start_median_error;
  int identified = -1, scalars = 0, within_10_percent = 0;
  double seconds = 0;
  std::string safeguards, message;
  bool Passed() const {
    return solved && loads && admissible_iterates && fit_error.sq < start_error.sq;
  }
};

std::string Run(const std::string& command) {
  std::string output;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return "popen failed";
  char buffer[4096];
  while (fgets(buffer, sizeof(buffer), pipe)) output += buffer;
  const int status = pclose(pipe);
  return status == 0 ? output : "FAILED (" + std::to_string(status) + "): " + output;
}

CaseResult RunCase(const SuiteCase& c, const std::string& dir) {
  CaseResult r;
  const auto start = std::chrono::steady_clock::now();
  std::string holdout_light, error, output;
  if (FLAGS_judge_only) {
    // A previous run's capture and fit: its solve.log holds ivory_solve's output.
    Scene capture;
    SceneLoadOptions names_only;
    names_only.load_photos = false;
    if (!LoadScene(dir + "/capture/scene.json", names_only, &capture, &error) ||
        !ReadFile(dir + "/solve.log", &output, &error)) {
      r.message = error;
      return r;
    }
    holdout_light = capture.lights.back().name;
    output = output.substr(output.find('\n') + 1);  // less the command line
  } else {
    if (!BuildCase(c, dir + "/capture", &holdout_light, &error)) {
      r.message = "capture: " + error;
      return r;
    }
    std::ostringstream cmd;
    cmd << FLAGS_solve << " --scene=" << dir << "/capture/scene.json --out=" << dir
        << "/fit --holdout=light:" << holdout_light << " --compare=false --progress=false"
        << " --threads=" << FLAGS_threads << " " << FLAGS_solve_flags;
    if (!c.fit.empty()) cmd << " --fit=" << c.fit;
    if (!c.init.empty()) cmd << " --init=" << c.init;
    if (c.iterations > 0) cmd << " --iterations=" << c.iterations;
    if (FLAGS_quick) cmd << " --iterations=" << (c.iterations > 0 ? 6 : 12);
    output = Run(cmd.str());
    std::ofstream(dir + "/solve.log") << cmd.str() << "\n" << output;
  }
  r.solved = output.rfind("FAILED", 0) != 0;
  const size_t s = output.find("safeguards: ");
  if (s != std::string::npos) {
    // "5 candidate step(s) rejected ..., 1 iteration(s) ..., ..." -> "5/1/2/1/0/12".
    std::istringstream line(output.substr(s + 12, output.find('\n', s) - s - 12));
    std::string word;
    while (line >> word) {
      if (!word.empty() && std::isdigit(static_cast<unsigned char>(word[0]))) {
        r.safeguards += (r.safeguards.empty() ? "" : "/") + word;
      }
    }
  }
  if (!r.solved) {
    r.message = "ivory_solve failed (see solve.log)";
    return r;
  }
  // Every iterate admissible.
  Scene start_scene;
  SceneLoadOptions geometry_only;
  geometry_only.load_photos = false;
  if (!LoadScene(dir + "/capture/scene.json", geometry_only, &start_scene, &error)) {
    r.message = error;
    return r;
  }
  const ParameterLayout layout = LayoutOf(start_scene);
  const DentinAdmissibility admissibility(start_scene, layout);
  std::string text;
  std::vector<ConvergenceRow> rows;
  if (!ReadFile(dir + "/fit/convergence.csv", &text, &error) ||
      !ParseConvergenceCsv(text, dir + "/fit/convergence.csv", 1 << 30, layout.size(), &rows,
                           &error)) {
    r.message = error;
    return r;
  }
  for (const ConvergenceRow& row : rows) {
    std::vector<double> u(layout.size());
    for (int i = 0; i < layout.size(); ++i) u[i] = ToUnconstrained(layout.kind(i), row.physical[i]);
    std::string why;
    if (!admissibility.Admissible(u, &why)) {
      r.admissible_iterates = false;
      r.message = "iteration " + std::to_string(row.iteration) + ": " + why;
    }
    ++r.iterates;
  }
  Scene fit_scene, truth_scene;
  r.loads = LoadScene(dir + "/fit/fit.json", geometry_only, &fit_scene, &error);
  if (!r.loads) {
    r.message = "fit.json: " + error;
    return r;
  }
  if (!LoadScene(dir + "/capture/truth.json", geometry_only, &truth_scene, &error)) {
    r.message = error;
    return r;
  }
  HoldoutRenders truth_renders, start_renders, fit_renders;
  if (!RenderHoldout(dir + "/capture/truth.json", holdout_light, &truth_renders, &error) ||
      !RenderHoldout(dir + "/capture/scene.json", holdout_light, &start_renders, &error) ||
      !RenderHoldout(dir + "/fit/fit.json", holdout_light, &fit_renders, &error)) {
    r.message = error;
    return r;
  }
  r.fit_error = CompareWithTruth(truth_renders, start_renders, fit_renders, &r.start_error);
  // Parameter errors over what was fitted (the start's own errors beside them).
  FitGroups groups;
  FitGroups::Parse(c.fit.empty() ? "enamel,dentin,shape" : c.fit, &groups, &error);
  const std::vector<bool> free = PhotoProblem::FreeMask(layout, groups);
  const std::vector<double> truth = PackParameters(truth_scene, layout);
  r.median_error =
      MedianRelativeErrorByGroup(layout, PackParameters(fit_scene, layout), truth, free);
  r.start_median_error =
      MedianRelativeErrorByGroup(layout, PackParameters(start_scene, layout), truth, free);
  if (FLAGS_standard_errors) {
    std::ostringstream se;
    se << FLAGS_solve << " --scene=" << dir
       << "/fit/fit.json --iterations=0 --standard_errors=" << dir
       << "/standard_errors.json --holdout=light:" << holdout_light
       << " --threads=" << FLAGS_threads << " --photo_spp=" << FLAGS_photo_spp;
    if (!c.fit.empty()) se << " --fit=" << c.fit;
    const std::string se_output = Run(se.str());
    std::ofstream(dir + "/standard_errors.log") << se.str() << "\n" << se_output;
    if (se_output.rfind("FAILED", 0) != 0 &&
        ReadFile(dir + "/standard_errors.json", &text, &error)) {
      const nlohmann::json j = nlohmann::json::parse(text);
      r.identified = 0;
      for (const auto& p : j.at("parameters")) {
        ++r.scalars;
        r.identified += p.at("identified").get<bool>();
        const double rel =
            p.at("relative_error").is_number() ? p.at("relative_error").get<double>() : INFINITY;
        r.within_10_percent += p.at("identified").get<bool>() && rel < 0.1;
      }
    }
  }
  r.seconds = FLAGS_judge_only
                  ? NAN
                  : std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

std::string Format(double v, const char* f = "%.3g") {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof(b), f, v);
  return b;
}

int Main(int argc, char** argv) {
  if (FLAGS_out.empty()) {
    std::fprintf(stderr, "robustness_suite: --out is required\n");
    return 2;
  }
  std::vector<SuiteCase> cases;
  for (const SuiteCase& c : AllCases()) {
    const bool quick_case = c.name == "ball_frontal" || c.name == "ellipsoid_dense";
    const bool named = FLAGS_cases == "all" ||
                       ("," + FLAGS_cases + ",").find("," + c.name + ",") != std::string::npos;
    if (named && (!FLAGS_quick || FLAGS_cases != "all" || quick_case)) cases.push_back(c);
  }
  if (cases.empty()) {
    std::fprintf(stderr, "robustness_suite: no case matches --cases=%s\n", FLAGS_cases.c_str());
    return 2;
  }
  std::string error;
  if (!MakeDirectories(FLAGS_out, &error)) {
    std::fprintf(stderr, "robustness_suite: %s\n", error.c_str());
    return 2;
  }
  std::ostringstream md;
  md << "# Robustness suite (issue 14)\n\n`";
  for (int i = 0; i < argc; ++i) md << (i ? " " : "") << argv[i];
  md << "`\n\nEach case: a synthetic capture (2 cameras x 4 lights, the last light's 2 photos held"
        " out, photos rendered from the truth at "
     << FLAGS_photo_spp << " spp), solved by `ivory_solve` with its defaults (only --holdout, and "
     << "the listed --fit/--init/--iterations). Held-out image error: the error the parameters "
        "cause on the "
     << "held-out photos, as the recovery study measures it: sqrt(Σ (f₁ − t₁)(f₂ − t₂) / Σ photo²)"
     << " from renders of the run (f) and of the truth (t) at two seeds of " << FLAGS_eval_spp / 2
     << " spp (0 for the truth; without the photos' and the renders' noise, which a fixed-seed "
     << "loss against the photos carries and which moves with the parameters); Δ: fit − start of "
     << "the squared relative error, ± its standard error (pixel-channels independent)."
     << " Parameter errors: median per group over the fitted scalars (relative; dentin weights "
     << "absolute), start -> fit. Identified: fitted scalars whose information at the fit stands "
     << "above the Jacobians' noise (`ivory_solve --standard_errors`), in brackets those whose "
     << "standard error is below 10 % of their value. Safeguards (ivory_solve's last line): "
     << "steps rejected by the step test / iterations without a step / returns to the best "
     << "iterate / matrix re-estimates / steps shrunk for the dentin / steps at a physical "
     << "limit.\n\n"
     << "| case | what | held-out error start -> fit (Δ ± SE) | pass | enamel σt | enamel α | "
        "dentin σt | dentin α | dentin weights | identified | safeguards | s |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  int failed = 0;
  for (const SuiteCase& c : cases) {
    std::fprintf(stderr, "robustness_suite: %s ...\n", c.name.c_str());
    const CaseResult r = RunCase(c, FLAGS_out + "/" + c.name);
    const bool pass = r.Passed();
    failed += !pass;
    auto group = [&](const char* g) {
      auto a = r.start_median_error.find(g), b = r.median_error.find(g);
      if (a == r.start_median_error.end() || b == r.median_error.end()) return std::string("-");
      return Format(a->second, "%.3f") + " -> " + Format(b->second, "%.3f");
    };
    md << "| " << c.name << " | " << c.what << " | " << Format(r.start_error.Relative(), "%.4f")
       << " -> " << Format(r.fit_error.Relative(), "%.4f") << " ("
       << Format(r.fit_error.change / r.fit_error.sq_ref, "%.2e") << " ± "
       << Format(r.fit_error.change_se / r.fit_error.sq_ref, "%.1e") << ") | "
       << (pass ? "yes" : "**no**" + (r.message.empty() ? "" : ": " + r.message)) << " | "
       << group("enamel.sigma_t") << " | " << group("enamel.albedo") << " | "
       << group("dentin.sigma_t") << " | " << group("dentin.albedo") << " | "
       << group("dentin_weights") << " | "
       << (r.identified >= 0 ? std::to_string(r.identified) + "/" + std::to_string(r.scalars) +
                                   " (" + std::to_string(r.within_10_percent) + ")"
                             : std::string("-"))
       << " | " << r.safeguards << " | " << Format(r.seconds, "%.0f") << " |\n";
    std::fprintf(stderr, "robustness_suite: %s %s (held-out %.4f -> %.4f; %.0f s) %s\n",
                 c.name.c_str(), pass ? "passed" : "FAILED", r.start_error.Relative(),
                 r.fit_error.Relative(), r.seconds, r.message.c_str());
    // Written after every case: a long run that is cut keeps what it measured.
    if (!WriteFileAtomic(FLAGS_out + "/ROBUSTNESS.md", md.str(), &error)) {
      std::fprintf(stderr, "robustness_suite: %s\n", error.c_str());
      return 2;
    }
  }
  md << "\n" << cases.size() - failed << " of " << cases.size() << " cases passed.\n";
  if (!WriteFileAtomic(FLAGS_out + "/ROBUSTNESS.md", md.str(), &error)) return 2;
  std::printf("%s", md.str().c_str());
  return failed == 0 ? 0 : 1;
}

}  // namespace
}  // namespace ivory

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "solves synthetic problems no default was tuned on with ivory_solve's defaults and checks "
      "that each ends with a lower held-out image error and every iterate admissible.\n"
      "  robustness_suite --out=DIR [--cases=ball_frontal,jaw] [--quick] [--threads=N]");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  FLAGS_logtostderr = true;
  google::InitGoogleLogging(argv[0]);
  return ivory::Main(argc, argv);
}
