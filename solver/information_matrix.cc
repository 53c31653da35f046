#include "solver/information_matrix.h"

#include <glog/logging.h>

#include "data/scene_parameters.h"
#include "model/parameter_layout.h"
#include "solver/distributed.h"

namespace ivory {

namespace {

// One photo's terms of the estimate, flattened: information (n x n), null variance (n), and
// with row weights the weighted matrix (n x n).
std::vector<double> PhotoTerms(const VolumePathTracer& tracer, const ParameterLayout& layout,
                               int photo_index, const std::vector<int>& parameters,
                               RenderOptions render, uint64_t seed,
                               const std::vector<double>* row_weights) {
  const Scene& scene = tracer.scene();
  const int n = static_cast<int>(parameters.size());
  CHECK(photo_index >= 0 && photo_index < static_cast<int>(scene.images.size()))
      << "photo index " << photo_index << " out of range";
  const Photo& photo = scene.images[photo_index];
  Eigen::MatrixXd j[2];
  for (int k = 0; k < 2; ++k) {
    render.seed = seed * 2000003u + 13u * photo_index + 1000u * (k + 1);
    const Eigen::MatrixXd full = tracer.RenderJacobian(photo.camera_index, photo.light_index,
                                                       layout, render, GradientPassOptions());
    j[k].resize(full.rows(), n);
    for (int c = 0; c < n; ++c) j[k].col(c) = full.col(parameters[c]);
  }
  if (!photo.mask.pixels.empty()) {
    const Eigen::Index pixels = j[0].rows() / 3;
    for (Eigen::Index p = 0; p < pixels; ++p) {
      if (photo.mask.pixels[p] != 0) continue;
      for (int k = 0; k < 2; ++k) j[k].middleRows(3 * p, 3).setZero();
    }
  }
  const Eigen::MatrixXd cross = j[0].transpose() * j[1];
  const Eigen::MatrixXd information = 0.5 * (cross + cross.transpose());
  const Eigen::VectorXd null_variance =
      (j[0].array() * j[1].array()).square().colwise().sum().matrix().transpose();
  std::vector<double> out(information.data(), information.data() + information.size());
  out.insert(out.end(), null_variance.data(), null_variance.data() + n);
  if (row_weights) {
    CHECK_EQ(static_cast<Eigen::Index>(row_weights->size()), j[0].rows()) << "one weight per row";
    const Eigen::Map<const Eigen::VectorXd> wv(row_weights->data(), row_weights->size());
    const Eigen::MatrixXd w = j[0].transpose() * wv.asDiagonal() * j[1];
    const Eigen::MatrixXd weighted = 0.5 * (w + w.transpose());
    out.insert(out.end(), weighted.data(), weighted.data() + weighted.size());
  }
  return out;
}

}  // namespace

InformationEstimate EstimateInformation(const VolumePathTracer& tracer,
                                        const std::vector<int>& photos,
                                        const std::vector<int>& parameters, RenderOptions render,
                                        uint64_t seed, const RowWeights& row_weights) {
  const ParameterLayout layout = LayoutOf(tracer.scene());
  const int n = static_cast<int>(parameters.size());
  const std::vector<std::vector<double>> terms =
      ProcessGroup::World().GatherItems(static_cast<int>(photos.size()), [&](int q) {
        if (!row_weights)
          return PhotoTerms(tracer, layout, photos[q], parameters, render, seed, nullptr);
        const std::vector<double> w = row_weights(q);
        return PhotoTerms(tracer, layout, photos[q], parameters, render, seed, &w);
      });
  InformationEstimate out;
  out.information = Eigen::MatrixXd::Zero(n, n);
  out.null_variance = Eigen::VectorXd::Zero(n);
  if (row_weights) out.weighted = Eigen::MatrixXd::Zero(n, n);
  const size_t nn = size_t(n) * n;
  for (const std::vector<double>& t : terms) {  // in photo order, whatever the processes
    CHECK_EQ(t.size(), nn + n + (row_weights ? nn : 0)) << "EstimateInformation: malformed terms";
    out.information += Eigen::Map<const Eigen::MatrixXd>(t.data(), n, n);
    out.null_variance += Eigen::Map<const Eigen::VectorXd>(t.data() + nn, n);
    if (row_weights) out.weighted += Eigen::Map<const Eigen::MatrixXd>(t.data() + nn + n, n, n);
  }
  return out;
}

}  // namespace ivory
