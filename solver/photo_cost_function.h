// One Ceres residual block per photo (ARCHITECTURE.md §6): r_i = sqrt(ρ_i) with Jacobian
// ∂ρ_i/∂u / (2 r_i), so that ½ Σ r_i² = ½ ρ and Jᵀr = ½ ∂ρ/∂u exactly, with O(P) memory per
// photo whatever the image size. The parameter blocks are the layout's blocks, in order.
#ifndef IVORY_SOLVER_PHOTO_COST_FUNCTION_H_
#define IVORY_SOLVER_PHOTO_COST_FUNCTION_H_

#include <ceres/ceres.h>

#include <vector>

#include "solver/scene_evaluator.h"

namespace ivory {

class PhotoCostFunction : public ceres::DynamicCostFunction {
 public:
  // `batch_sink`, when not null, receives the batch losses of every evaluation (the Problem's
  // record of the last evaluation's per-batch terms, for common-random-number comparisons).
  PhotoCostFunction(SceneEvaluator* evaluator, int photo,
                    std::array<double, kLossBatches>* batch_sink = nullptr);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  SceneEvaluator* evaluator_;
  int photo_;
  std::array<double, kLossBatches>* batch_sink_;
};

// Deforms the dentin meshes (and sets every medium) once per evaluation point, before Ceres
// evaluates the residual blocks: `u` is the Problem's parameter storage. Then renders the
// photos of the evaluation, shared out over the processes (SceneEvaluator::EvaluatePhotos),
// so that each PhotoCostFunction only reads its photo's result: Ceres sums them in block order
// on every process, as in one.
class SceneUpdateCallback : public ceres::EvaluationCallback {
 public:
  // `photos`: the photos of the residual blocks, in block order.
  SceneUpdateCallback(SceneEvaluator* evaluator, const double* u, std::vector<int> photos)
      : evaluator_(evaluator), u_(u), photos_(std::move(photos)) {}
  // The photos that the next evaluation alone needs (a minibatch); after it, all again.
  void set_next_photos(std::vector<int> photos) { next_ = std::move(photos); }
  void PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) override {
    if (new_evaluation_point) evaluator_->SetUnconstrained(u_);
    evaluator_->EvaluatePhotos(next_.empty() ? photos_ : next_, evaluate_jacobians);
    next_.clear();
  }

 private:
  SceneEvaluator* evaluator_;
  const double* u_;
  std::vector<int> photos_, next_;
};

}  // namespace ivory

#endif  // IVORY_SOLVER_PHOTO_COST_FUNCTION_H_
