#include "solver/information_matrix.h"

#include <glog/logging.h>

#include "data/scene_parameters.h"
#include "model/parameter_layout.h"

namespace ivory {

InformationEstimate EstimateInformation(const VolumePathTracer& tracer,
                                        const std::vector<int>& photos,
                                        const std::vector<int>& parameters, RenderOptions render,
                                        uint64_t seed,
                                        const std::vector<std::vector<double>>* row_weights) {
  const Scene& scene = tracer.scene();
  const ParameterLayout layout = LayoutOf(scene);
  const int n = static_cast<int>(parameters.size());
  InformationEstimate out;
  out.information = Eigen::MatrixXd::Zero(n, n);
  out.null_variance = Eigen::VectorXd::Zero(n);
  if (row_weights) {
    CHECK_EQ(row_weights->size(), photos.size()) << "one row-weight vector per photo";
    out.weighted = Eigen::MatrixXd::Zero(n, n);
  }
  for (size_t q = 0; q < photos.size(); ++q) {
    const int photo_index = photos[q];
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
    out.information += 0.5 * (cross + cross.transpose());
    out.null_variance +=
        (j[0].array() * j[1].array()).square().colwise().sum().matrix().transpose();
    if (row_weights) {
      const std::vector<double>& w = (*row_weights)[q];
      CHECK_EQ(static_cast<Eigen::Index>(w.size()), j[0].rows()) << "one weight per row";
      const Eigen::Map<const Eigen::VectorXd> wv(w.data(), w.size());
      const Eigen::MatrixXd weighted = j[0].transpose() * wv.asDiagonal() * j[1];
      out.weighted += 0.5 * (weighted + weighted.transpose());
    }
  }
  return out;
}

}  // namespace ivory
