// The study's measures against the truth: see study_evaluation.h.
#include "bench/study/study_evaluation.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "data/downsample.h"
#include "data/scene_parameters.h"
#include "solver/scene_evaluator.h"

namespace ivory::study {

std::string FormatModelError(const ImageSums& s) {
  return Fmt("%.4f", s.ModelRelative()) + " (floor " + Fmt("%.4f", s.ModelNoiseFloor()) + ")";
}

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

ImageErrors EvaluateImages(const Capture& c, const std::vector<double>& physical,
                           const StudyConfig& cfg,
                           std::vector<std::array<std::vector<Rgb>, 2>>* record_truth) {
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

double ScalarError(const RunResult& r, const Capture& c, int i) {
  const double t = c.truth_physical[i];
  return std::abs(r.final_values[i] - t) / (t != 0 ? std::abs(t) : 1.0);
}

}  // namespace ivory::study
