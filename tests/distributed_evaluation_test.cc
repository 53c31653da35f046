// SceneEvaluator::EvaluatePhotos (what the processes of `mpirun ivory_solve` exchange, and what
// Ceres' cost functions then read): its results are EvaluatePhoto's bit for bit, and a stored
// result never outlives the state it was rendered at (a stale one would hand Ceres the loss of
// another seed or point). In one process; tests/mpi_solve_test.sh runs several.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "data/scene_parameters.h"
#include "solver/distributed.h"
#include "solver/information_matrix.h"
#include "solver/scene_evaluator.h"
#include "tests/test_scenes.h"

namespace ivory {
namespace {

Scene TwoPhotoScene() {
  Scene scene = testing::LitSphereToothScene(2);
  PointLight second = scene.lights[0];
  second.name = "L2";
  second.position = {-25, 20, 70};
  scene.lights.push_back(second);
  for (int l = 0; l < 2; ++l) {
    Photo photo;
    photo.camera = "c";
    photo.light = scene.lights[l].name;
    photo.camera_index = 0;
    photo.light_index = l;
    photo.image = Image(scene.cameras[0].width, scene.cameras[0].height, 3);
    for (float& v : photo.image.pixels) v = 0.05f;
    scene.images.push_back(photo);
  }
  return scene;
}

SceneEvaluatorOptions Options() {
  SceneEvaluatorOptions o;
  o.render.spp = 2;
  o.render.seed = 5;
  o.render.threads = 2;
  return o;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

void ExpectSame(const PhotoEvaluation& a, const PhotoEvaluation& b, bool gradient) {
  EXPECT_TRUE(SameBits(a.loss, b.loss)) << a.loss << " vs " << b.loss;
  for (int k = 0; k < kLossBatches; ++k) EXPECT_TRUE(SameBits(a.batch_loss[k], b.batch_loss[k]));
  if (!gradient) return;
  ASSERT_EQ(a.gradient_u.size(), b.gradient_u.size());
  ASSERT_FALSE(a.gradient_u.empty());
  for (size_t i = 0; i < a.gradient_u.size(); ++i) {
    EXPECT_TRUE(SameBits(a.gradient_u[i], b.gradient_u[i])) << i;
    EXPECT_TRUE(SameBits(a.gradient_physical[i], b.gradient_physical[i])) << i;
  }
}

TEST(DistributedEvaluationTest, ResultsAreEvaluatePhotosBitForBit) {
  ASSERT_EQ(ProcessGroup::World().size(), 1);
  SceneEvaluator stored(TwoPhotoScene(), Options());
  const SceneEvaluator fresh(TwoPhotoScene(), Options());
  const std::vector<PhotoEvaluation> all = stored.EvaluatePhotos({0, 1}, true);
  ASSERT_EQ(all.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    const PhotoEvaluation direct = fresh.EvaluatePhoto(i, true);
    ExpectSame(all[i], direct, true);
    ExpectSame(stored.EvaluatePhoto(i, true), direct, true);  // the stored result
  }
  EXPECT_NE(all[0].loss, all[1].loss);  // two different photos, not one result twice
  // Renders travel too (the comparison images).
  const std::vector<PhotoEvaluation> renders = stored.EvaluatePhotos({1}, false, true);
  const std::vector<Rgb> direct = fresh.EvaluatePhoto(1, false, true).rendered;
  ASSERT_EQ(renders[0].rendered.size(), direct.size());
  for (size_t p = 0; p < direct.size(); ++p) {
    for (int c = 0; c < 3; ++c) EXPECT_TRUE(SameBits(renders[0].rendered[p][c], direct[p][c]));
  }
}

TEST(DistributedEvaluationTest, StoredResultsFollowTheState) {
  SceneEvaluator stored(TwoPhotoScene(), Options());
  SceneEvaluator fresh(TwoPhotoScene(), Options());
  const double before = stored.EvaluatePhotos({0, 1}, false)[0].loss;

  // A loss-only result does not stand in for a gradient.
  ExpectSame(stored.EvaluatePhoto(0, true), fresh.EvaluatePhoto(0, true), true);

  stored.set_seed(6);
  fresh.set_seed(6);
  stored.EvaluatePhotos({0, 1}, false);
  const PhotoEvaluation seeded = stored.EvaluatePhoto(0, false);
  ExpectSame(seeded, fresh.EvaluatePhoto(0, false), false);
  EXPECT_NE(seeded.loss, before);

  std::vector<double> u = stored.Unconstrained();
  u[0] += 0.3;
  stored.SetUnconstrained(u.data());
  fresh.SetUnconstrained(u.data());
  ExpectSame(stored.EvaluatePhotos({0}, true)[0], fresh.EvaluatePhoto(0, true), true);
  EXPECT_NE(stored.EvaluatePhoto(0, false).loss, seeded.loss);

  stored.set_spp(3);
  fresh.set_spp(3);
  ExpectSame(stored.EvaluatePhoto(0, false), fresh.EvaluatePhoto(0, false), false);
  stored.EvaluatePhotos({0}, false);
  stored.set_normaliser(2 * stored.normaliser());
  fresh.set_normaliser(2 * fresh.normaliser());
  ExpectSame(stored.EvaluatePhoto(0, false), fresh.EvaluatePhoto(0, false), false);
}

// Photos of more tiles than SceneEvaluatorOptions::chunk_tiles are evaluated chunk by chunk (the
// items that the processes share out): the renders are the whole photo's bit for bit, the loss,
// its batches and the gradient equal the whole photo's to rounding (the chunks' sums added in
// chunk order), and EvaluatePhotos returns EvaluatePhoto's chunked result bit for bit.
// 3 x 3 tiles: chunk_tiles 4 gives 3 chunks (tiles 0 3 6, 1 4 7, 2 5 8), 1 gives 9.
TEST(DistributedEvaluationTest, ChunksOfAPhotoAddUpToTheWholePhoto) {
  Scene scene = TwoPhotoScene();
  scene.cameras[0] = testing::LookAtCamera("c", {0, 0, 60}, 40, 36, 120);  // 3 x 3 tiles
  for (Photo& photo : scene.images) {
    photo.image = Image(40, 36, 3);
    for (float& v : photo.image.pixels) v = 0.05f;
    photo.mask = Image(40, 36, 1);
    for (int p = 0; p < 40 * 36; ++p) photo.mask.pixels[p] = p % 7 == 3 ? 0.f : 1.f;
  }
  SceneEvaluatorOptions whole_options = Options();
  whole_options.chunk_tiles = 0;
  const SceneEvaluator whole(scene, whole_options);
  EXPECT_EQ(whole.NumChunks(0), 1);
  for (int chunk_tiles : {4, 1}) {
    SceneEvaluatorOptions options = Options();
    options.chunk_tiles = chunk_tiles;
    const SceneEvaluator chunked(scene, options), shared(scene, options);
    EXPECT_EQ(chunked.NumChunks(1), chunk_tiles == 4 ? 3 : 9);
    const std::vector<PhotoEvaluation> all = shared.EvaluatePhotos({0, 1}, true);
    for (int i = 0; i < 2; ++i) {
      const PhotoEvaluation a = whole.EvaluatePhoto(i, true, true);
      const PhotoEvaluation b = chunked.EvaluatePhoto(i, true, true);
      ASSERT_EQ(a.rendered.size(), b.rendered.size());
      for (size_t p = 0; p < a.rendered.size(); ++p) {
        for (int c = 0; c < 3; ++c) ASSERT_TRUE(SameBits(a.rendered[p][c], b.rendered[p][c])) << p;
      }
      EXPECT_NEAR(b.loss, a.loss, 1e-13 * a.loss);
      for (int k = 0; k < kLossBatches; ++k) {
        EXPECT_NEAR(b.batch_loss[k], a.batch_loss[k], 1e-13 * a.loss) << k;
      }
      double norm = 0;
      for (double g : a.gradient_u) norm = std::max(norm, std::abs(g));
      ASSERT_GT(norm, 0);
      for (size_t j = 0; j < a.gradient_u.size(); ++j) {
        EXPECT_NEAR(b.gradient_u[j], a.gradient_u[j], 1e-12 * norm) << j;
      }
      EXPECT_EQ(b.image_stats.paths, a.image_stats.paths);
      EXPECT_EQ(b.gradient_stats.paths, a.gradient_stats.paths);
      ExpectSame(all[i], b, true);
    }
  }
}

// The Gauss–Newton information of a photo of more than 64 tiles is estimated chunk by chunk
// (each chunk's Jacobian rendered over its tiles only): the sum equals the estimate from the
// whole photo's Jacobians (same seeds), the mask and the row weights applied to the right rows.
TEST(DistributedEvaluationTest, InformationOfALargePhotoByChunks) {
  Scene scene = TwoPhotoScene();
  scene.render.spp = 1;
  scene.render.max_depth = 3;
  const int w = 144, h = 128;  // 9 x 8 = 72 tiles: chunks of 64 and 8
  scene.cameras[0] = testing::LookAtCamera("c", {0, 0, 60}, w, h, 40);
  for (Photo& photo : scene.images) {
    photo.image = Image(w, h, 3);
    photo.mask = Image(w, h, 1);
    for (int p = 0; p < w * h; ++p) photo.mask.pixels[p] = p % 5 == 2 ? 0.f : 1.f;
  }
  const VolumePathTracer tracer(scene);
  const ParameterLayout layout = LayoutOf(scene);
  const std::vector<int> parameters = {0, 1, 2, 3, 4, 5};
  RenderOptions render;
  render.threads = 2;
  const uint64_t seed = 11;
  auto weights = [&](int q) {
    std::vector<double> v(3 * size_t(w) * h);
    for (size_t r = 0; r < v.size(); ++r) v[r] = 1.0 + 0.5 * ((r + q) % 3);
    return v;
  };
  const InformationEstimate chunked =
      EstimateInformation(tracer, {1}, parameters, render, seed, weights);
  // The whole photo's Jacobians, with EstimateInformation's seeds for photo 1.
  Eigen::MatrixXd j[2];
  for (int k = 0; k < 2; ++k) {
    RenderOptions o = render;
    o.seed = seed * 2000003u + 13u * 1 + 1000u * (k + 1);
    const Eigen::MatrixXd full = tracer.RenderJacobian(0, 1, layout, o, GradientPassOptions());
    ASSERT_EQ(full.rows(), 3 * w * h);
    j[k].resize(full.rows(), 6);
    for (int c = 0; c < 6; ++c) j[k].col(c) = full.col(parameters[c]);
    for (int p = 0; p < w * h; ++p) {
      if (p % 5 == 2) j[k].middleRows(3 * p, 3).setZero();
    }
  }
  const std::vector<double> wv = weights(0);
  const Eigen::Map<const Eigen::VectorXd> wmap(wv.data(), wv.size());
  const Eigen::MatrixXd cross = j[0].transpose() * j[1];
  const Eigen::MatrixXd information = 0.5 * (cross + cross.transpose());
  const Eigen::MatrixXd wc = j[0].transpose() * wmap.asDiagonal() * j[1];
  const Eigen::MatrixXd weighted = 0.5 * (wc + wc.transpose());
  const Eigen::VectorXd null_variance =
      (j[0].array() * j[1].array()).square().colwise().sum().matrix().transpose();
  ASSERT_GT(information.norm(), 0);
  EXPECT_LT((chunked.information - information).norm(), 1e-12 * information.norm());
  EXPECT_LT((chunked.weighted - weighted).norm(), 1e-12 * weighted.norm());
  EXPECT_LT((chunked.null_variance - null_variance).norm(), 1e-12 * null_variance.norm());
}

}  // namespace
}  // namespace ivory
