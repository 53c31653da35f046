#include "solver/information_matrix.h"

#include <glog/logging.h>

#include <algorithm>

#include "data/scene_parameters.h"
#include "model/parameter_layout.h"
#include "solver/distributed.h"

namespace ivory {

namespace {

// A photo of more than this many render tiles is estimated in n = ceil(tiles / kChunkTiles)
// chunks, chunk c the tiles t with t mod n = c (RenderChunkCount, as SceneEvaluator's; the items
// that the processes share out, their terms added in chunk order): it bounds the dense Jacobians'
// memory (64 tiles x 256 pixels x 3 rows x P doubles) and lets one large photo keep every process
// busy. Photos of at most this many tiles are one chunk.
constexpr int kChunkTiles = 64;

int NumChunks(const Camera& camera) {
  return RenderChunkCount(camera.width, camera.height, kChunkTiles);
}

// One chunk of one photo's terms of the estimate, flattened: information (n x n), null variance
// (n), the elements' null variance (n x n), and with row weights (the photo's, 3 per pixel) the
// weighted matrix (n x n).
std::vector<double> ChunkTerms(const VolumePathTracer& tracer, const ParameterLayout& layout,
                               int photo_index, int chunk, const std::vector<int>& parameters,
                               RenderOptions render, uint64_t seed,
                               const std::vector<double>* photo_row_weights) {
  const Scene& scene = tracer.scene();
  const int n = static_cast<int>(parameters.size());
  CHECK(photo_index >= 0 && photo_index < static_cast<int>(scene.images.size()))
      << "photo index " << photo_index << " out of range";
  const Photo& photo = scene.images[photo_index];
  const Camera& camera = scene.cameras[photo.camera_index];
  const int tiles = RenderTileCount(camera.width, camera.height);
  const bool whole = NumChunks(camera) == 1;
  std::vector<char> traced(tiles, 0);
  const int num_chunks = NumChunks(camera);
  for (int t = chunk; t < tiles; t += num_chunks) traced[t] = 1;
  if (!whole) render.traced_tiles = &traced;
  // The chunk's pixels in row-major order: the Jacobians' row blocks.
  std::vector<size_t> pixels;
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      if (whole || traced[RenderTileOf(x, y, camera.width)]) {
        pixels.push_back(size_t(y) * camera.width + x);
      }
    }
  }
  Eigen::MatrixXd j[2];
  for (int k = 0; k < 2; ++k) {
    render.seed = seed * 2000003u + 13u * photo_index + 1000u * (k + 1);
    const Eigen::MatrixXd full = tracer.RenderJacobian(photo.camera_index, photo.light_index,
                                                       layout, render, GradientPassOptions());
    CHECK_EQ(full.rows(), 3 * Eigen::Index(pixels.size())) << "photo " << photo_index;
    j[k].resize(full.rows(), n);
    for (int c = 0; c < n; ++c) j[k].col(c) = full.col(parameters[c]);
  }
  if (!photo.mask.pixels.empty()) {
    for (size_t b = 0; b < pixels.size(); ++b) {
      if (photo.mask.pixels[pixels[b]] != 0) continue;
      for (int k = 0; k < 2; ++k) j[k].middleRows(3 * b, 3).setZero();
    }
  }
  std::vector<double> chunk_weights;
  const std::vector<double>* row_weights = nullptr;
  if (photo_row_weights) {
    CHECK_EQ(photo_row_weights->size(), 3 * size_t(camera.width) * camera.height)
        << "one weight per row";
    chunk_weights.reserve(3 * pixels.size());
    for (size_t p : pixels) {
      for (int c = 0; c < 3; ++c) chunk_weights.push_back((*photo_row_weights)[3 * p + c]);
    }
    row_weights = &chunk_weights;
  }
  const Eigen::MatrixXd cross = j[0].transpose() * j[1];
  const Eigen::MatrixXd information = 0.5 * (cross + cross.transpose());
  const Eigen::VectorXd null_variance =
      (j[0].array() * j[1].array()).square().colwise().sum().matrix().transpose();
  const Eigen::MatrixXd squares =
      j[0].array().square().matrix().transpose() * j[1].array().square().matrix();
  const Eigen::MatrixXd element_null_variance = 0.5 * (squares + squares.transpose());
  std::vector<double> out(information.data(), information.data() + information.size());
  out.insert(out.end(), null_variance.data(), null_variance.data() + n);
  out.insert(out.end(), element_null_variance.data(),
             element_null_variance.data() + element_null_variance.size());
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
  // The items: every chunk of every photo of the list, photo by photo.
  std::vector<std::pair<int, int>> items;  // (position in `photos`, chunk)
  for (size_t q = 0; q < photos.size(); ++q) {
    const Photo& photo = tracer.scene().images[photos[q]];
    for (int c = 0; c < NumChunks(tracer.scene().cameras[photo.camera_index]); ++c) {
      items.emplace_back(static_cast<int>(q), c);
    }
  }
  const std::vector<std::vector<double>> terms =
      ProcessGroup::World().GatherItems(static_cast<int>(items.size()), [&](int k) {
        const auto [q, chunk] = items[k];
        if (!row_weights) {
          return ChunkTerms(tracer, layout, photos[q], chunk, parameters, render, seed, nullptr);
        }
        const std::vector<double> w = row_weights(q);
        return ChunkTerms(tracer, layout, photos[q], chunk, parameters, render, seed, &w);
      });
  InformationEstimate out;
  out.information = Eigen::MatrixXd::Zero(n, n);
  out.null_variance = Eigen::VectorXd::Zero(n);
  out.element_null_variance = Eigen::MatrixXd::Zero(n, n);
  if (row_weights) out.weighted = Eigen::MatrixXd::Zero(n, n);
  const size_t nn = size_t(n) * n;
  for (const std::vector<double>& t : terms) {  // in item order, whatever the processes
    CHECK_EQ(t.size(), 2 * nn + n + (row_weights ? nn : 0))
        << "EstimateInformation: malformed terms";
    out.information += Eigen::Map<const Eigen::MatrixXd>(t.data(), n, n);
    out.null_variance += Eigen::Map<const Eigen::VectorXd>(t.data() + nn, n);
    out.element_null_variance += Eigen::Map<const Eigen::MatrixXd>(t.data() + nn + n, n, n);
    if (row_weights) {
      out.weighted += Eigen::Map<const Eigen::MatrixXd>(t.data() + 2 * nn + n, n, n);
    }
  }
  return out;
}

}  // namespace ivory
