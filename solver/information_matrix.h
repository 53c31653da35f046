// The Gauss–Newton information of the photos about a set of parameters: A = Σ_p J̄_pᵀ J̄_p, J̄_p
// the Jacobian of the expected image of photo p (valid pixels only) with respect to physical
// values. The renderer gives only noisy Jacobians, and JᵀJ of one render counts its own noise
// as information (with tens of thousands of noisy rows that bias dwarfs the signal), so A is
// estimated from the cross product of two independent renders: E[J₁ᵀ J₂] = J̄ᵀ J̄. The estimate
// is symmetric but may be indefinite where the photos carry little information.
#ifndef IVORY_SOLVER_INFORMATION_MATRIX_H_
#define IVORY_SOLVER_INFORMATION_MATRIX_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

#include "data/scene.h"
#include "render/volume_path_tracer.h"

namespace ivory {

struct InformationEstimate {
  Eigen::MatrixXd information;  // ½ Σ_p (J₁ᵀJ₂ + J₂ᵀJ₁), physical units
  // Per parameter, Σ_rows (J₁ J₂)²: the variance of information(i, i) were the column pure
  // noise (its z = information(i, i) / sqrt(null_variance(i)) says whether it is not).
  Eigen::VectorXd null_variance;
  // The same for every element: ½ Σ_rows ((J₁ᵢ J₂ⱼ)² + (J₁ⱼ J₂ᵢ)²), the variance of
  // information(i, j) were columns i and j unrelated noise (an upper bound for the symmetrised
  // element); its diagonal is null_variance.
  Eigen::MatrixXd element_null_variance;
  // With row weights w: ½ Σ_p (J₁ᵀ diag(w_p) J₂ + transpose), e.g. the sandwich's middle term.
  Eigen::MatrixXd weighted;
};

// The per-photo row weights of EstimateInformation: one weight per Jacobian row (3 per pixel)
// of the q-th photo of the list.
using RowWeights = std::function<std::vector<double>(int q)>;

// `parameters`: layout indices (LayoutOf(tracer.scene())); `photos`: indices into
// tracer.scene().images (masks loaded). Each Jacobian is rendered with `render` (spp, threads,
// max_depth); the seeds are derived from `seed`, the photo and the render. `row_weights`, when
// set, is called by the process that renders the photo, once per chunk of it (the estimate is
// collective: the photos, and chunks of 64 render tiles of the larger ones, are shared out over
// ProcessGroup::World() and their terms summed in list order on every process, so that the
// result does not depend on the number of processes).
InformationEstimate EstimateInformation(const VolumePathTracer& tracer,
                                        const std::vector<int>& photos,
                                        const std::vector<int>& parameters, RenderOptions render,
                                        uint64_t seed, const RowWeights& row_weights = nullptr);

}  // namespace ivory

#endif  // IVORY_SOLVER_INFORMATION_MATRIX_H_
