#include "solver/scene_evaluator.h"

#include <cmath>

#include <glog/logging.h>

#include <algorithm>
#include <cstring>

namespace ivory {

SceneEvaluator::SceneEvaluator(Scene scene, const SceneEvaluatorOptions& options)
    : options_(options), scene_(std::make_unique<Scene>(std::move(scene))) {
  layout_ = LayoutOf(*scene_);
  tracer_ = std::make_unique<VolumePathTracer>(*scene_);
  u_ = ToUnconstrained(PackParameters(*scene_, layout_), layout_);
  // A value on a bound that the transform reaches only at infinity (absorption 1, a clear
  // layer) would start where the sigmoid is flat to 1e-9 and never move: start such variables
  // inside |u| <= kMaxStartMagnitude instead (absorption 1 -> 0.9933).
  for (int i = 0; i < layout_.size(); ++i) {
    const ParameterKind kind = layout_.kind(i);
    if (kind == ParameterKind::kAbsorption || kind == ParameterKind::kBeta ||
        kind == ParameterKind::kDiffuseAlbedo || kind == ParameterKind::kG) {
      u_[i] = std::clamp(u_[i], -kMaxStartMagnitude, kMaxStartMagnitude);
    }
  }
  // The scene's values become exactly ToPhysical(u).
  std::vector<double> start = u_;
  u_.clear();
  SetUnconstrained(start.data());
  std::vector<int> all(num_photos());
  for (int i = 0; i < num_photos(); ++i) all[i] = i;
  normaliser_ = std::max(1.0, CountValid(all));
}

double SceneEvaluator::CountValid(const std::vector<int>& photos) const {
  double m = 0;
  for (int i : photos) {
    const Photo& photo = scene_->images[i];
    const size_t pixels = size_t(photo.image.width) * photo.image.height;
    if (photo.mask.pixels.empty()) {
      m += 3.0 * pixels;
      continue;
    }
    for (size_t p = 0; p < pixels; ++p) m += photo.mask.pixels[p] != 0 ? 3 : 0;
  }
  return m;
}

std::vector<double> SceneEvaluator::Unconstrained() const { return u_; }

void SceneEvaluator::SetUnconstrained(const double* u) {
  std::vector<double> new_u(u, u + layout_.size());
  const std::vector<double> x = ToPhysical(new_u, layout_);
  std::vector<Eigen::Vector3d> old_weights;
  for (const Tooth& t : scene_->teeth) old_weights.push_back(t.dentin_weights);
  UnpackParameters(x, layout_, scene_.get());
  for (size_t t = 0; t < scene_->teeth.size(); ++t) {
    if (scene_->teeth[t].dentin_weights != old_weights[t] || u_.empty()) {
      tracer_->mutable_embree()->SetDentinWeights(t, scene_->teeth[t].dentin_weights);
    }
  }
  u_ = std::move(new_u);
}

double BatchSumStandardError(const std::array<double, kLossBatches>& batches) {
  double mean = 0;
  for (double v : batches) mean += v / kLossBatches;
  double ss = 0;
  for (double v : batches) ss += (v - mean) * (v - mean);
  return std::sqrt(kLossBatches * ss / (kLossBatches - 1));
}

PhotoEvaluation SceneEvaluator::EvaluatePhoto(int index, bool gradient, bool keep_render) const {
  const Photo& photo = scene_->images[index];
  CHECK(!photo.image.pixels.empty()) << "photo " << photo.file << " is not loaded";
  PhotoEvaluation result;
  const std::vector<Rgb> rendered = tracer_->RenderRadiance(
      photo.camera_index, photo.light_index, options_.render, &result.image_stats);
  std::vector<Rgb> adjoint(rendered.size(), Rgb::Zero());
  double sum = 0;
  for (size_t p = 0; p < rendered.size(); ++p) {
    if (!photo.mask.pixels.empty() && photo.mask.pixels[p] == 0) continue;
    const Rgb ref(photo.image.pixels[3 * p], photo.image.pixels[3 * p + 1],
                  photo.image.pixels[3 * p + 2]);
    const Rgb diff = rendered[p] - ref;
    const double term = diff.square().sum();
    sum += term;
    result.batch_loss[p % kLossBatches] += term / normaliser_;
    adjoint[p] = 2.0 * diff / normaliser_;
  }
  result.loss = sum / normaliser_;
  if (gradient) {
    std::vector<double> physical(layout_.size(), 0.0);
    RenderOptions grad_options = options_.render;
    if (options_.gradient_spp > 0) grad_options.spp = options_.gradient_spp;
    GradientPassOptions gopts;
    gopts.reuse_image_samples = options_.reuse_image_samples;
    gopts.dentin_interface_term = options_.dentin_interface_term;
    tracer_->RenderGradient(photo.camera_index, photo.light_index, adjoint, layout_,
                            grad_options, gopts, &physical, &result.gradient_stats);
    result.gradient_u = ChainToUnconstrained(physical, u_, layout_);
    result.gradient_physical = std::move(physical);
  }
  if (keep_render) result.rendered = rendered;
  return result;
}

}  // namespace ivory
