// How well a set of photos can pin down the parameters at all, whatever the optimiser: the
// covariance of the least-squares estimate that the loss of ARCHITECTURE.md §6 defines, caused
// by the photos' own Monte Carlo noise (the sandwich / Cramér–Rao form for an unweighted
// least-squares fit):
//
//   Cov(x̂) ≈ A⁻¹ B A⁻¹,   A = Σ_p J_pᵀ J_p,   B = Σ_p J_pᵀ diag(var_p) J_p,
//
// J_p the Jacobian of the expected image of photo p with respect to the free physical values
// at the true parameters and var_p the per-pixel variance of that photo. Both are estimated
// with the renderer: A and B use the cross products of two independent Jacobian renders
// (E[J₁ᵀ J₂] = J̄ᵀ J̄, where J ᵀJ of one noisy render would count its own noise as
// information), and var_p comes from the spread of repeated renders scaled to the photo's spp.
// A parameter whose standard error is large against its value is not identified by the photos;
// its strongest correlation names what it trades off against.
#ifndef IVORY_SOLVER_PARAMETER_COVARIANCE_H_
#define IVORY_SOLVER_PARAMETER_COVARIANCE_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "data/scene.h"

namespace ivory {

struct ParameterCovarianceOptions {
  int jacobian_spp = 64;  // per Jacobian render (two independent ones per photo)
  int variance_renders = 4;
  int variance_spp = 16;  // per variance render
  // The photos' samples per pixel and the factor they were downsampled by: a fitted pixel
  // averages photo_spp * downsample² samples.
  int photo_spp = 64;
  int downsample = 1;
  int max_depth = -1;
  int threads = 0;
  uint64_t seed = 1;
  // Eigen-directions of the (relative-unit) information matrix below this fraction of the
  // largest count as carrying no information.
  double min_relative_information = 1e-7;
};

struct ParameterCovariance {
  std::vector<int> parameters;  // layout indices of the free scalars, in order
  std::vector<std::string> names;
  std::vector<double> values;          // physical values the Jacobians were taken at
  Eigen::MatrixXd covariance;          // of the physical values
  std::vector<double> standard_error;  // sqrt of the diagonal
  std::vector<double> relative_error;  // standard_error / |value|
  // False: the photos' information on the parameter is not above the Jacobians' noise, or it
  // loads on a direction the photos carry no information on (its errors are then infinite).
  std::vector<bool> identified;
  // A_ii over its standard deviation were the Jacobian column pure noise: below 3 the photos'
  // sensitivity to the parameter is not distinguishable from the renders' noise.
  std::vector<double> information_z;
  std::vector<double> information_eigenvalues;  // of A in relative units, ascending
  std::vector<int> most_correlated;             // index into `parameters` of the strongest partner
  std::vector<double> correlation;              // that correlation coefficient
  double seconds = 0;
};

// `scene`: at the parameters to analyse (the truth, for a synthetic capture), photos and masks
// loaded, already at the fitted resolution. `photos`: indices of the fitted photos. `free`: one
// flag per layout scalar (PhotoProblem::FreeMask). False with *error when nothing is free or
// the photos see none of the free parameters. Collective over ProcessGroup::World() (the
// photos' renders are shared out; the result does not depend on the number of processes).
bool EstimateParameterCovariance(const Scene& scene, const std::vector<int>& photos,
                                 const std::vector<bool>& free,
                                 const ParameterCovarianceOptions& options,
                                 ParameterCovariance* result, std::string* error);

}  // namespace ivory

#endif  // IVORY_SOLVER_PARAMETER_COVARIANCE_H_
