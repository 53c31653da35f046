#include "solver/parameter_covariance.h"

#include <glog/logging.h>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <limits>

#include "data/scene_parameters.h"
#include "model/parameter_layout.h"
#include "render/volume_path_tracer.h"
#include "solver/information_matrix.h"

namespace ivory {

bool EstimateParameterCovariance(const Scene& scene, const std::vector<int>& photos,
                                 const std::vector<bool>& free,
                                 const ParameterCovarianceOptions& options,
                                 ParameterCovariance* result, std::string* error) {
  const auto start = std::chrono::steady_clock::now();
  const ParameterLayout layout = LayoutOf(scene);
  CHECK_EQ(static_cast<int>(free.size()), layout.size()) << "one free flag per layout scalar";
  CHECK(options.jacobian_spp > 0 && options.variance_renders >= 2 && options.variance_spp > 0 &&
        options.photo_spp > 0 && options.downsample > 0)
      << "invalid ParameterCovarianceOptions";
  ParameterCovariance out;
  for (int i = 0; i < layout.size(); ++i) {
    if (free[i]) out.parameters.push_back(i);
  }
  const int n = static_cast<int>(out.parameters.size());
  if (n == 0) {
    *error = "parameter covariance: no free parameters";
    return false;
  }
  const std::vector<double> x = PackParameters(scene, layout);
  for (int i : out.parameters) {
    out.names.push_back(layout.name(i));
    out.values.push_back(x[i]);
  }
  const VolumePathTracer tracer(scene);
  RenderOptions render;
  render.max_depth = options.max_depth;
  render.threads = options.threads;
  const double samples_per_photo_pixel =
      double(options.photo_spp) * options.downsample * options.downsample;

  // ---- Per-pixel variance of each photo, from the spread of repeated renders (by the
  // process that renders the photo's Jacobians: EstimateInformation's row weights).
  auto variance_of = [&](int q) {
    const int photo_index = photos[q];
    const Photo& photo = scene.images[photo_index];
    RenderOptions variance_render = render;
    std::vector<std::vector<Rgb>> renders;
    variance_render.spp = options.variance_spp;
    for (int r = 0; r < options.variance_renders; ++r) {
      variance_render.seed = options.seed * 1000003u + 7u * photo_index + 101u * (r + 1);
      renders.push_back(
          tracer.RenderRadiance(photo.camera_index, photo.light_index, variance_render));
    }
    const size_t pixels = renders[0].size();
    std::vector<double> variance(3 * pixels, 0.0);
    for (size_t p = 0; p < pixels; ++p) {
      Rgb mean = Rgb::Zero();
      for (const auto& img : renders) mean += img[p];
      mean /= options.variance_renders;
      Rgb ss = Rgb::Zero();
      for (const auto& img : renders) ss += (img[p] - mean).square();
      // Variance of one sample = variance of a variance_spp mean * variance_spp.
      const Rgb per_sample = ss / (options.variance_renders - 1) * options.variance_spp;
      for (int c = 0; c < 3; ++c) variance[3 * p + c] = per_sample[c] / samples_per_photo_pixel;
    }
    return variance;
  };
  // ---- A and B from two independent Jacobians of the expected image.
  render.spp = options.jacobian_spp;
  const InformationEstimate estimate =
      EstimateInformation(tracer, photos, out.parameters, render, options.seed, variance_of);
  const Eigen::MatrixXd& a = estimate.information;
  const Eigen::MatrixXd& b = estimate.weighted;
  const Eigen::VectorXd& a_null_variance = estimate.null_variance;
  // ---- Sandwich covariance A⁻¹ B A⁻¹, in relative units (column i scaled by |x_i|) so that
  // eigenvalues of different parameters compare. Directions whose information is not positive
  // above the noise of the estimate (A is a cross product of two noisy Jacobians and may be
  // indefinite there) are not identified: parameters that load on them get an infinite error.
  Eigen::VectorXd scale(n);
  for (int i = 0; i < n; ++i) scale[i] = out.values[i] != 0 ? std::abs(out.values[i]) : 1.0;
  const Eigen::MatrixXd a_rel = scale.asDiagonal() * a * scale.asDiagonal();
  // B is a covariance: project its noisy cross-product estimate onto the positive cone so that
  // the sandwich is one too (variances >= 0, |correlations| <= 1).
  Eigen::MatrixXd b_rel = scale.asDiagonal() * b * scale.asDiagonal();
  {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eb(b_rel);
    b_rel = eb.eigenvectors() * eb.eigenvalues().cwiseMax(0.0).asDiagonal() *
            eb.eigenvectors().transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(a_rel);
  const double largest = eig.eigenvalues().maxCoeff();
  if (!(largest > 0)) {
    *error = "parameter covariance: the photos carry no information on the free parameters";
    return false;
  }
  Eigen::VectorXd inverse = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd unidentified = Eigen::VectorXd::Zero(n);  // weight on dropped directions
  for (int k = 0; k < n; ++k) {
    const double lambda = eig.eigenvalues()[k];
    if (lambda > options.min_relative_information * largest) {
      inverse[k] = 1.0 / lambda;
    } else {
      unidentified += eig.eigenvectors().col(k).cwiseAbs2();
    }
  }
  const Eigen::MatrixXd a_pinv =
      eig.eigenvectors() * inverse.asDiagonal() * eig.eigenvectors().transpose();
  const Eigen::MatrixXd cov_rel = a_pinv * b_rel * a_pinv;
  out.covariance = scale.asDiagonal().inverse() * cov_rel * scale.asDiagonal().inverse();
  out.information_eigenvalues.assign(eig.eigenvalues().data(), eig.eigenvalues().data() + n);
  const double inf = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    // Identified: the photos' information on it stands above the Jacobians' own noise (z of
    // A_ii against a pure-noise column), it does not load on a dropped direction, and its
    // variance estimate is positive.
    out.information_z.push_back(a(i, i) / std::sqrt(std::max(a_null_variance[i], 1e-300)));
    const bool identified =
        out.information_z.back() >= 3.0 && unidentified[i] < 0.01 && cov_rel(i, i) > 0;
    out.identified.push_back(identified);
    const double rel = std::sqrt(std::max(0.0, cov_rel(i, i)));
    out.relative_error.push_back(identified ? rel : inf);
    out.standard_error.push_back(identified ? rel * scale[i] : inf);
    int partner = -1;
    double best = 0;
    for (int k = 0; k < n; ++k) {
      if (k == i) continue;
      const double denom = std::sqrt(cov_rel(i, i) * cov_rel(k, k));
      const double r = denom > 0 ? cov_rel(i, k) / denom : 0;
      if (partner < 0 || std::abs(r) > std::abs(best)) {
        partner = k;
        best = r;
      }
    }
    out.most_correlated.push_back(partner);
    out.correlation.push_back(best);
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  *result = std::move(out);
  return true;
}

}  // namespace ivory
