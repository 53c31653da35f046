// The ceres::Problem of a fit: one PhotoCostFunction residual block per training photo, the
// parameter blocks of the layout (in unconstrained variables, stored here), a
// SceneUpdateCallback that moves the scene to each evaluation point, and blocks held constant
// when their group is not being fitted.
#ifndef IVORY_SOLVER_PHOTO_PROBLEM_H_
#define IVORY_SOLVER_PHOTO_PROBLEM_H_

#include <ceres/ceres.h>

#include <memory>
#include <string>
#include <vector>

#include "solver/photo_cost_function.h"
#include "solver/scene_evaluator.h"

namespace ivory {

// Which parameter groups are fitted; names as in --fit: enamel, dentin, shape, surface, gums,
// diffuse.
struct FitGroups {
  bool enamel = true, dentin = true, shape = true, surface = false, gums = false, diffuse = false;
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

  // Holds every block outside `groups` constant; returns the free blocks' storage.
  std::vector<double*> SetFitGroups(const FitGroups& groups);
  // Per free scalar, whether it is free (layout order).
  std::vector<bool> FreeMask() const;

 private:
  SceneEvaluator* evaluator_;
  std::vector<double> u_;
  std::unique_ptr<SceneUpdateCallback> callback_;
  std::unique_ptr<ceres::Problem> problem_;
  std::vector<ceres::ResidualBlockId> residuals_;
  std::vector<bool> free_blocks_;
};

}  // namespace ivory

#endif  // IVORY_SOLVER_PHOTO_PROBLEM_H_
