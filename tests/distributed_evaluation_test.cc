// SceneEvaluator::EvaluatePhotos (what the processes of `mpirun ivory_solve` exchange, and what
// Ceres' cost functions then read): its results are EvaluatePhoto's bit for bit, and a stored
// result never outlives the state it was rendered at (a stale one would hand Ceres the loss of
// another seed or point). In one process; tests/mpi_solve_test.sh runs several. Also the loss
// without the render's variance that Gauss–Newton's step test can use.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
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

// The scene's photos become its own renders at `spp` (seed `seed`): a reference whose only
// difference from the scene's expected images is that render's noise.
void SetPhotosToRendersOfTheScene(int spp, uint64_t seed, Scene* scene) {
  SceneEvaluatorOptions reference = Options();
  reference.render.spp = spp;
  reference.render.seed = seed;
  const SceneEvaluator high(*scene, reference);
  for (int i = 0; i < static_cast<int>(scene->images.size()); ++i) {
    const std::vector<Rgb> c = high.EvaluatePhoto(i, false, true).rendered;
    for (size_t p = 0; p < c.size(); ++p) {
      for (int k = 0; k < 3; ++k) scene->images[i].image.pixels[3 * p + k] = float(c[p][k]);
    }
  }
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
  // Every element's: ½ Σ_rows ((J₁ᵢ J₂ⱼ)² + (J₁ⱼ J₂ᵢ)²), row by row; its diagonal null_variance.
  Eigen::MatrixXd element(6, 6);
  for (int a = 0; a < 6; ++a) {
    for (int b = 0; b < 6; ++b) {
      double sum = 0;
      for (Eigen::Index r = 0; r < j[0].rows(); ++r) {
        sum += 0.5 * (std::pow(j[0](r, a) * j[1](r, b), 2) + std::pow(j[0](r, b) * j[1](r, a), 2));
      }
      element(a, b) = sum;
    }
  }
  EXPECT_LT((chunked.element_null_variance - element).norm(), 1e-12 * element.norm());
  EXPECT_LT((chunked.element_null_variance.diagonal() - null_variance).norm(),
            1e-12 * null_variance.norm());
}

// SceneEvaluator::VarianceFreeBatchLoss is (1/M) Σ (C₁ − K)(C₂ − K) of two independent half-spp
// renders: its expectation is the squared bias alone. The photos here are a 512-spp render of
// the scene itself (another seed), so the squared bias is the reference's own noise, at most
// 8/512 of the 8-spp render's variance V₈ (less with stratified samples); the plain loss ρ
// holds V₈ as well. V₈ is measured independently, from the per-pixel spread of the 8-spp renders
// over the seeds. Half of photo 1 is masked where its reference is 10: a mask ignored would add
// ~100 per pixel-channel. What it would miss: nothing about the seeds' derivation beyond their
// independence (the halves sharing a seed would give 2 V₈).
TEST(VarianceFreeLossTest, HasTheSquaredBiasAloneAsItsExpectation) {
  Scene scene = TwoPhotoScene();
  SetPhotosToRendersOfTheScene(512, 99, &scene);
  Photo& masked = scene.images[1];
  masked.mask = Image(masked.image.width, masked.image.height, 1);
  for (size_t p = 0; p < masked.mask.pixels.size(); ++p) {
    const bool valid = p % 2 == 0;
    masked.mask.pixels[p] = valid ? 1.0f : 0.0f;
    if (!valid) {
      for (int k = 0; k < 3; ++k) masked.image.pixels[3 * p + k] = 10.0f;
    }
  }
  SceneEvaluatorOptions options = Options();
  options.render.spp = 8;
  SceneEvaluator evaluator(scene, options);
  const std::vector<int> photos = {0, 1};
  constexpr int kSeeds = 32;
  std::vector<double> plain, variance_free, difference;
  // Per seed, the valid pixel-channels of both photos' 8-spp renders, in one row.
  std::vector<std::vector<double>> renders;
  for (int s = 0; s < kSeeds; ++s) {
    evaluator.set_seed(1000 + s);
    const std::vector<PhotoEvaluation> e = evaluator.EvaluatePhotos(photos, false, true);
    double rho = 0;
    renders.emplace_back();
    for (int i = 0; i < 2; ++i) {
      rho += e[i].loss;
      const Image& mask = evaluator.scene().images[i].mask;
      for (size_t p = 0; p < e[i].rendered.size(); ++p) {
        if (!mask.pixels.empty() && mask.pixels[p] == 0) continue;
        for (int k = 0; k < 3; ++k) renders.back().push_back(e[i].rendered[p][k]);
      }
    }
    bool finite = true;
    const std::array<double, kLossBatches> batches =
        evaluator.VarianceFreeBatchLoss(photos, &finite);
    ASSERT_TRUE(finite);
    EXPECT_EQ(evaluator.options().render.seed, uint64_t(1000 + s));  // left as it was
    EXPECT_EQ(evaluator.options().render.spp, 8);
    double rho_free = 0;
    for (double b : batches) rho_free += b;
    plain.push_back(rho);
    variance_free.push_back(rho_free);
    difference.push_back(rho - rho_free);
  }
  // V₈ = (1/M) Σ_valid per-pixel variance from the spread over the seeds: Σ_s w_s / (N − 1)
  // with w_s = (1/M) Σ_j (x_sj − x̄_j)², nearly independent over s, whence its standard error.
  const size_t m = renders[0].size();
  ASSERT_EQ(double(m), evaluator.normaliser());
  std::vector<double> centre(m, 0.0), w(kSeeds, 0.0);
  for (const auto& r : renders) {
    for (size_t j = 0; j < m; ++j) centre[j] += r[j] / kSeeds;
  }
  for (int s = 0; s < kSeeds; ++s) {
    for (size_t j = 0; j < m; ++j)
      w[s] += (renders[s][j] - centre[j]) * (renders[s][j] - centre[j]);
    w[s] /= m;
  }
  auto mean_and_se = [](const std::vector<double>& v, double* se) {
    double m = 0, q = 0;
    for (double x : v) m += x;
    m /= v.size();
    for (double x : v) q += (x - m) * (x - m);
    *se = std::sqrt(q / (v.size() - 1) / v.size());
    return m;
  };
  double se_free = 0, se_plain = 0, se_difference = 0;
  const double mean_free = mean_and_se(variance_free, &se_free);
  const double mean_plain = mean_and_se(plain, &se_plain);
  const double mean_difference = mean_and_se(difference, &se_difference);
  double se_w = 0;
  const double variance = mean_and_se(w, &se_w) * kSeeds / (kSeeds - 1);
  const double se_variance = se_w * kSeeds / (kSeeds - 1);
  std::printf(
      "V8 %.4g +- %.2g; plain loss %.4g +- %.2g, minus variance-free %.4g +- %.2g; "
      "variance-free %.4g +- %.2g; bias bound %.3g\n",
      variance, se_variance, mean_plain, se_plain, mean_difference, se_difference, mean_free,
      se_free, variance * 8 / 512);
  ASSERT_GT(variance, 0);
  EXPECT_GT(mean_free, -3 * se_free);
  EXPECT_LT(mean_free, variance * 8 / 512 + 3 * se_free);
  // What it removed is the render's variance.
  EXPECT_NEAR(mean_difference, variance,
              3 * std::sqrt(se_difference * se_difference + se_variance * se_variance));
  EXPECT_GT(mean_plain, mean_free + 10 * se_difference);
}

// Gauss–Newton's noise shrinkage reads the gradient's Monte Carlo covariance from the spread of
// its render tiles' terms (SceneEvaluator::GradientNoiseCovariance). The terms sum to the
// gradient; with photos rendered from the scene itself the expected gradient is zero tile by
// tile (the image and gradient passes are independent), and then the covariance's diagonal is
// unbiased for the variance of the gradient over seeds; away from it, it is larger.
TEST(GradientNoiseCovarianceTest, IsTheGradientsVarianceOverSeedsWhereItsExpectationIsZero) {
  Scene scene = TwoPhotoScene();
  scene.teeth[0].dentin_modes = testing::StretchModes(scene.teeth[0].dentin_mesh, 0.3);
  SetPhotosToRendersOfTheScene(1024, 77, &scene);
  SceneEvaluatorOptions options = Options();
  options.render.spp = 4;
  options.chunk_tiles = 4;  // 3 chunks per photo: their tiles travel and add up too
  SceneEvaluator evaluator(scene, options);
  const ParameterLayout& layout = evaluator.layout();
  // The first tooth's enamel and dentin extinction and albedo (red) and its dentin weights.
  const std::vector<int> parameters = {layout.ToothMedium(0, false, MediumParameter::kSigmaT),
                                       layout.ToothMedium(0, false, MediumParameter::kAlbedo),
                                       layout.ToothMedium(0, true, MediumParameter::kSigmaT),
                                       layout.ToothMedium(0, true, MediumParameter::kAlbedo),
                                       layout.ToothDentinWeights(0),
                                       layout.ToothDentinWeights(0) + 1};
  const int n = static_cast<int>(parameters.size());
  constexpr int kSeeds = 48;
  std::vector<double> sum(n, 0.0), sum2(n, 0.0), diagonal(n, 0.0);
  for (int s = 0; s < kSeeds; ++s) {
    evaluator.set_seed(500 + s);
    const std::vector<PhotoEvaluation> e = evaluator.EvaluatePhotos({0, 1}, true);
    const Eigen::MatrixXd c = evaluator.GradientNoiseCovariance({0, 1}, parameters);
    for (int a = 0; a < n; ++a) {
      double g = 0;
      for (const PhotoEvaluation& photo : e) {
        g += photo.gradient_u[parameters[a]];
        double tiles = 0;  // the photo's tile terms add up to its gradient
        for (const auto& tile : photo.tile_gradients) {
          for (const auto& [index, value] : tile) tiles += index == parameters[a] ? value : 0.0;
        }
        EXPECT_NEAR(tiles, photo.gradient_physical[parameters[a]], 1e-12 * (1 + std::abs(tiles)));
      }
      sum[a] += g;
      sum2[a] += g * g;
      diagonal[a] += c(a, a) / kSeeds;
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(c);
    EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-12 * eig.eigenvalues().maxCoeff());
  }
  // A sample variance of 48 draws has a relative SE of sqrt(2/47) = 21 %; the tiles' mean, of
  // hundreds of terms, far less. 3 SE either way.
  for (int a = 0; a < n; ++a) {
    const double mean = sum[a] / kSeeds;
    const double variance = (sum2[a] - kSeeds * mean * mean) / (kSeeds - 1);
    std::printf("%s: over seeds %.4g, from the tiles %.4g\n", layout.name(parameters[a]).c_str(),
                variance, diagonal[a]);
    ASSERT_GT(variance, 0) << layout.name(parameters[a]);
    EXPECT_NEAR(diagonal[a] / variance, 1.0, 0.62) << layout.name(parameters[a]);
  }
}

}  // namespace
}  // namespace ivory
