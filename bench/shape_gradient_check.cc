// The dentin-weight derivative on the synthetic incisor, at the level of expectations (issue 13,
// ARCHITECTURE.md §5 and §7): for one photo of the recovery study's rig (one tooth, lights on
// the whole sphere, no backdrop), the mean analytic derivative of the image mean over
// independent seeds against central differences of the expected image mean (one common seed
// per ± pair; fixed-proposal renders, or the normal sampler with --fd_fixed_proposal=false,
// which is the less noisy on this tooth), for each blend weight. Three analytic estimators at
// the same seeds: the gradient pass's (the interface term with common random numbers), the
// interface term from an independent stream (the estimator before; their variance x time
// ratio measures the common numbers), and the biased one without the term.
// tests/gradient_statistics_test.cc checks the same on a two-region ball; this program checks
// the mesh tooth the study fits, where the statistics would take too long for CI.
//
//   shape_gradient_check --light=3 --seeds=1024 --pairs=512 --fd_fixed_proposal=false
//   shape_gradient_check --light=0 --seeds=256 --pairs=0     # the estimators' variances only
//
#include <gflags/gflags.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "data/scene_parameters.h"
#include "data/synthetic_capture.h"
#include "render/volume_path_tracer.h"
#include "tests/sample_statistics.h"

DEFINE_int32(camera, 0, "camera of the study's rig (0 center, 1 left, 2 right)");
DEFINE_int32(light, 1, "light of the study's rig (0..13; odd ones are behind the tooth)");
DEFINE_int32(width, 48, "photo width (the study fits 64x48)");
DEFINE_int32(height, 36, "photo height");
DEFINE_int32(seeds, 64, "independent seeds of the analytic derivative");
DEFINE_int32(spp, 16, "samples per pixel of each analytic pass");
DEFINE_int32(pairs, 128, "independent ± pairs of the finite difference (0: analytic only)");
DEFINE_int32(pair_spp, 16, "samples per pixel of each finite-difference render");
DEFINE_double(step, 0.3, "finite-difference step in the weights");
DEFINE_bool(fd_fixed_proposal, true,
            "finite differences of fixed-proposal renders (false: the normal sampler, common "
            "seeds per ± pair)");
DEFINE_double(proposal_sigma_t, 2.0, "fixed-proposal extinction, 1/mm");
DEFINE_int32(max_depth, 16, "scattering vertices per path (both estimators)");
DEFINE_bool(truth, true, "at the study's truth (weights 0.30/-0.15/0.44); false: at weights 0");
DEFINE_int32(threads, 2, "render threads");

namespace ivory {
namespace {

using testing::ImageMean;
using testing::MeanAndError;
using testing::Summarize;

int Run() {
  SyntheticCaptureOptions so;
  so.teeth = 1;
  so.cameras = 3;
  so.lights = 14;
  so.width = FLAGS_width;
  so.height = FLAGS_height;
  so.full_sphere_lights = true;
  so.backdrop = false;
  Scene capture, truth;
  std::string error;
  if (!BuildSyntheticCapture(so, &capture, &truth, &error)) {
    std::fprintf(stderr, "BuildSyntheticCapture: %s\n", error.c_str());
    return 1;
  }
  Scene& scene = FLAGS_truth ? truth : capture;
  VolumePathTracer tracer(scene);
  const ParameterLayout layout = LayoutOf(scene);
  const std::vector<double> x0 = PackParameters(scene, layout);
  const int n = FLAGS_width * FLAGS_height;
  const std::vector<Rgb> adjoint(n, Rgb::Constant(1.0 / (3.0 * n)));
  const auto t0 = std::chrono::steady_clock::now();
  auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };

  RenderOptions options;
  options.spp = FLAGS_spp;
  options.max_depth = FLAGS_max_depth;
  options.threads = FLAGS_threads;
  // The estimator (common random numbers at the interface term's virtual vertex), the one
  // before it (an independent stream there), and the biased one without the term.
  GradientPassOptions with, independent, without;
  independent.interface_common_random_numbers = false;
  without.dentin_interface_term = false;
  const int w0 = layout.ToothDentinWeights(0);
  std::vector<std::vector<double>> g_with(3), g_independent(3), g_without(3);
  double t_with = 0, t_independent = 0;
  for (int k = 0; k < FLAGS_seeds; ++k) {
    options.seed = 100 + k;
    std::vector<double> g(layout.size(), 0.0), f(layout.size(), 0.0), h(layout.size(), 0.0);
    double t = seconds();
    tracer.RenderGradient(FLAGS_camera, FLAGS_light, adjoint, layout, options, with, &g);
    t_with += seconds() - t;
    t = seconds();
    tracer.RenderGradient(FLAGS_camera, FLAGS_light, adjoint, layout, options, independent, &f);
    t_independent += seconds() - t;
    tracer.RenderGradient(FLAGS_camera, FLAGS_light, adjoint, layout, options, without, &h);
    for (int i = 0; i < 3; ++i) {
      g_with[i].push_back(g[w0 + i]);
      g_independent[i].push_back(f[w0 + i]);
      g_without[i].push_back(h[w0 + i]);
    }
  }
  std::printf(
      "analytic passes: %.1f s (common numbers %.1f s, independent %.1f s); image "
      "mean %.5g\n",
      seconds(), t_with, t_independent,
      ImageMean(tracer.RenderRadiance(FLAGS_camera, FLAGS_light, options)));
  for (int i = 0; i < 3; ++i) {
    const MeanAndError a = Summarize(g_with[i]), c = Summarize(g_independent[i]);
    std::printf(
        "%s  common numbers G %+.4e ± %.1e  independent G %+.4e ± %.1e  (z of the "
        "difference %+.2f)  variance x time, independent / common: %.2f\n",
        layout.name(w0 + i).c_str(), a.mean, a.se, c.mean, c.se,
        (a.mean - c.mean) / std::hypot(a.se, c.se),
        c.se * c.se * t_independent / (a.se * a.se * t_with));
  }

  RenderOptions fp = options;
  fp.spp = FLAGS_pair_spp;
  fp.fixed_proposal = FLAGS_fd_fixed_proposal;
  fp.proposal_sigma_t = FLAGS_proposal_sigma_t;
  auto mean_at = [&](int i, double delta) {
    std::vector<double> x = x0;
    x[w0 + i] += delta;
    UnpackParameters(x, layout, &scene);
    tracer.mutable_embree()->SetDentinWeights(0, scene.teeth[0].dentin_weights);
    return ImageMean(tracer.RenderRadiance(FLAGS_camera, FLAGS_light, fp));
  };
  for (int i = 0; i < 3; ++i) {
    if (FLAGS_pairs < 2) {
      const MeanAndError a = Summarize(g_with[i]), b = Summarize(g_without[i]);
      std::printf("%s  G %+.4e ± %.1e  | without the term G %+.4e ± %.1e\n",
                  layout.name(w0 + i).c_str(), a.mean, a.se, b.mean, b.se);
      continue;
    }
    std::vector<double> fd;
    for (int k = 0; k < FLAGS_pairs; ++k) {
      fp.seed = 5000 + k;
      fd.push_back((mean_at(i, FLAGS_step) - mean_at(i, -FLAGS_step)) / (2 * FLAGS_step));
    }
    mean_at(i, 0.0);
    const MeanAndError f = Summarize(fd), a = Summarize(g_with[i]), b = Summarize(g_without[i]);
    std::printf(
        "%s  G %+.4e ± %.1e  FD %+.4e ± %.1e  z %+.2f  | without the term G %+.4e ± %.1e  z "
        "%+.2f  (%.1f s)\n",
        layout.name(w0 + i).c_str(), a.mean, a.se, f.mean, f.se,
        (a.mean - f.mean) / std::hypot(a.se, f.se), b.mean, b.se,
        (b.mean - f.mean) / std::hypot(b.se, f.se), seconds());
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace
}  // namespace ivory

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "The dentin-weight derivative of one study photo's mean: analytic (mean over seeds) "
      "against expected finite differences.");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  return ivory::Run();
}
