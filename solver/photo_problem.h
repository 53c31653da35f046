// The ceres::Problem of a fit: one PhotoCostFunction residual block per training photo, the
// parameter blocks of the layout (in unconstrained variables, stored here), a
// SceneUpdateCallback that moves the scene to each evaluation point, and blocks held constant
// when their group is not being fitted.
#ifndef IVORY_SOLVER_PHOTO_PROBLEM_H_
#define IVORY_SOLVER_PHOTO_PROBLEM_H_

#include <ceres/ceres.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "solver/photo_cost_function.h"
#include "solver/scene_evaluator.h"

namespace ivory {

// Which parameter groups are fitted; names as in --fit: enamel, dentin, shape, surface, gums,
// diffuse, and phase (the phase functions of the fitted media; without it β, g1, g2 stay at
// their starting values).
struct FitGroups {
  bool enamel = true, dentin = true, shape = true, surface = false, gums = false, diffuse = false;
  bool phase = false;
  // Parses "enamel,dentin,shape"; false + error on an unknown name.
  static bool Parse(const std::string& list, FitGroups* groups, std::string* error);
  std::string ToString() const;
  bool Fits(const std::string& block_name) const;  // e.g. "teeth[0].dentin_weights"
};

class PhotoProblem {
 public:
  // `u` initial unconstrained values (layout order); `training` the photos in the loss.
  PhotoProblem(SceneEvaluator* evaluator, const std::vector<int>& training,
               const std::vector<double>& u);

  ceres::Problem* problem() { return problem_.get(); }
  std::vector<double>& u() { return u_; }
  const std::vector<ceres::ResidualBlockId>& residuals() const { return residuals_; }
  // Per training photo (in the order given), the batch losses (PhotoEvaluation::batch_loss) of
  // its residual block's last evaluation.
  const std::vector<std::array<double, kLossBatches>>& last_batch_losses() const {
    return last_batch_losses_;
  }

  // The residual blocks that the next Problem::Evaluate evaluates, when not all (a minibatch):
  // only their photos are rendered for it.
  void SetNextEvaluation(const std::vector<ceres::ResidualBlockId>& blocks);

  // Holds every block outside `groups` constant; returns the free blocks' storage. With
  // `phase_manifolds`, the phase scalars of free media are held by a ceres::SubsetManifold
  // when groups.phase is off (for Ceres' solvers; Adam holds them with a zero step instead,
  // since Problem::Evaluate reports gradients in the tangent space of a manifold).
  std::vector<double*> SetFitGroups(const FitGroups& groups, bool phase_manifolds);
  // Per scalar (layout order), whether it is fitted under `groups`.
  static std::vector<bool> FreeMask(const ParameterLayout& layout, const FitGroups& groups);

 private:
  SceneEvaluator* evaluator_;
  std::vector<int> training_;
  std::vector<double> u_;
  std::unique_ptr<SceneUpdateCallback> callback_;
  std::unique_ptr<ceres::Problem> problem_;
  std::vector<ceres::ResidualBlockId> residuals_;
  std::vector<std::array<double, kLossBatches>> last_batch_losses_;
};

}  // namespace ivory

#endif  // IVORY_SOLVER_PHOTO_PROBLEM_H_
