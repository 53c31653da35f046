#include "solver/photo_cost_function.h"

#include <cmath>
#include <vector>

namespace ivory {

PhotoCostFunction::PhotoCostFunction(SceneEvaluator* evaluator, int photo,
                                     std::array<double, kLossBatches>* batch_sink)
    : evaluator_(evaluator), photo_(photo), batch_sink_(batch_sink) {
  for (const ParameterBlock& block : evaluator_->layout().blocks()) AddParameterBlock(block.size);
  SetNumResiduals(1);
}

bool PhotoCostFunction::Evaluate(double const* const* parameters, double* residuals,
                                 double** jacobians) const {
  const auto& blocks = evaluator_->layout().blocks();
  std::vector<double> u(evaluator_->layout().size());
  for (size_t b = 0; b < blocks.size(); ++b) {
    std::copy(parameters[b], parameters[b] + blocks[b].size, u.begin() + blocks[b].offset);
  }
  // Cheap when Ceres' EvaluationCallback has already moved the scene to this point.
  if (u != evaluator_->Unconstrained()) evaluator_->SetUnconstrained(u.data());
  const PhotoEvaluation e = evaluator_->EvaluatePhoto(photo_, jacobians != nullptr);
  if (batch_sink_) *batch_sink_ = e.batch_loss;
  if (!std::isfinite(e.loss)) return false;
  const double r = std::sqrt(e.loss);
  residuals[0] = r;
  if (jacobians) {
    for (size_t b = 0; b < blocks.size(); ++b) {
      if (!jacobians[b]) continue;
      for (int i = 0; i < blocks[b].size; ++i) {
        const double g = e.gradient_u[blocks[b].offset + i];
        if (!std::isfinite(g)) return false;
        jacobians[b][i] = r > 0 ? g / (2 * r) : 0.0;
      }
    }
  }
  return true;
}

}  // namespace ivory
