// The loss of ARCHITECTURE.md §6 and its gradient, photo by photo: ρ_i = (1/M) Σ_valid Σ_c
// (C − Cref)², rendered with the image pass (seed A), differentiated by the gradient pass
// (seed B, adjoint 2 (C − Cref)/M). Owns a working copy of the scene whose parameters follow
// the optimiser's unconstrained variables u.
#ifndef IVORY_SOLVER_SCENE_EVALUATOR_H_
#define IVORY_SOLVER_SCENE_EVALUATOR_H_

#include <Eigen/Core>
#include <array>
#include <map>
#include <memory>
#include <mutex>
#include <vector>

#include "data/scene.h"
#include "data/scene_parameters.h"
#include "model/parameter_layout.h"
#include "render/volume_path_tracer.h"

namespace ivory {

// Largest |u| a bounded parameter (sigmoid or tanh transform) starts from.
constexpr double kMaxStartMagnitude = 5.0;

struct SceneEvaluatorOptions {
  RenderOptions render;  // image pass: spp, seed, threads, fixed_proposal, ...
  int gradient_spp = 0;  // gradient pass samples per pixel; 0: render.spp
  // The gradient pass reuses the image pass's samples (biased; for tests only).
  bool reuse_image_samples = false;
  // The dentin interface term of the gradient pass (GradientPassOptions). It only changes the
  // dentin weights' derivatives and costs up to 2x the pass, so a fit that holds the shape turns
  // it off (PhotoProblem::SetFitGroups).
  bool dentin_interface_term = true;
  // A photo of more than this many render tiles (kRenderTileSize squares) is evaluated in
  // n = ceil(tiles / chunk_tiles) chunks, chunk c the tiles t with t mod n = c (interleaved:
  // each holds some of the tooth and some of the background, so chunks cost alike), and the
  // processes of a distributed solve share the chunks out: a few large photos still keep every
  // process busy. Each process renders all its chunks of a photo in one pass. The chunks' sums
  // are added in chunk order, so a fit depends on this value (at the level of rounding) but
  // not on the process or thread count. 0: one chunk per photo.
  int chunk_tiles = 64;
};

// The loss is also summed in this many interleaved pixel batches (pixel p in batch p mod K):
// their spread estimates the Monte Carlo standard error of a loss, or of a change of the loss
// under common random numbers (Gauss–Newton's step test), from one render.
constexpr int kLossBatches = 16;

// The standard error of Σ_b x_b for K exchangeable batch sums: sqrt(K · sample variance).
double BatchSumStandardError(const std::array<double, kLossBatches>& batches);

struct PhotoEvaluation {
  double loss = 0;                                // ρ_i
  std::array<double, kLossBatches> batch_loss{};  // ρ_i's terms by batch (they sum to ρ_i)
  std::vector<double> gradient_u;                 // ∂ρ_i/∂u when requested
  std::vector<double> gradient_physical;          // ∂ρ_i/∂x (physical values) when requested
  // With the gradient: its terms render tile by tile (physical; (index, value) lists, tiles
  // without a term left out). They sum to gradient_physical and are independent Monte Carlo
  // estimates: their spread is the gradient's noise (SceneEvaluator::GradientNoiseCovariance).
  VolumePathTracer::TileGradients tile_gradients;
  std::vector<Rgb> rendered;  // C^A, when requested
  RenderStats image_stats, gradient_stats;
};

class SceneEvaluator {
 public:
  // `scene` must have its photos loaded (Photo::image).
  SceneEvaluator(Scene scene, const SceneEvaluatorOptions& options);

  const ParameterLayout& layout() const { return layout_; }
  const Scene& scene() const { return *scene_; }
  const VolumePathTracer& tracer() const { return *tracer_; }  // at the current parameters
  int num_photos() const { return static_cast<int>(scene_->images.size()); }
  const SceneEvaluatorOptions& options() const { return options_; }
  void set_dentin_interface_term(bool on);

  // M: valid pixel-channels of the given photos (the normaliser of ρ).
  double CountValid(const std::vector<int>& photos) const;
  void set_normaliser(double m);
  double normaliser() const { return normaliser_; }
  // Seed of the image pass (the gradient pass uses an independent stream of the same seed).
  void set_seed(uint64_t seed);
  void set_spp(int spp);

  // Chunks of a photo (SceneEvaluatorOptions::chunk_tiles): at least 1.
  int NumChunks(int photo) const;

  // Current unconstrained variables, and setting them (the scene's media and surfaces follow;
  // dentin meshes are deformed and refit only when their weights change). Not thread-safe.
  std::vector<double> Unconstrained() const;
  void SetUnconstrained(const double* u);

  // ρ_i at the current parameters; with `gradient`, also ∂ρ_i/∂u. A photo that EvaluatePhotos
  // evaluated at the current parameters, seed and settings is not rendered again: its stored
  // result is returned (not with keep_render).
  PhotoEvaluation EvaluatePhoto(int photo, bool gradient, bool keep_render = false) const;

  // Collective over ProcessGroup::World(): EvaluatePhoto of every photo of `photos`, each chunk
  // of each photo rendered by one process (the owner of its position in the list of the
  // photos' chunks, SceneEvaluatorOptions::chunk_tiles) and the results exchanged,
  // so that every process returns all of them, bit for bit what one process computes. Without
  // keep_render the results are also stored for EvaluatePhoto (the cost functions that Ceres
  // calls after PrepareForEvaluation), and photos already stored are not rendered again.
  std::vector<PhotoEvaluation> EvaluatePhotos(const std::vector<int>& photos, bool gradient,
                                              bool keep_render = false) const;

  // The covariance of the Monte Carlo noise of Σ_i ∂ρ_i/∂u over `photos`, restricted to
  // `parameters` (layout indices), from their gradient evaluations at the current point (stored
  // ones reused): Σ_tiles g_t g_tᵀ over every photo's render tiles, g_t a tile's term in u. The
  // tiles' terms are independent, so this is unbiased where the gradient's expectation is zero
  // tile by tile and too large by the tiles' signal Σ E[g_t] E[g_t]ᵀ elsewhere: a test of
  // "is this gradient noise" that errs toward yes where few tiles carry the signal.
  Eigen::MatrixXd GradientNoiseCovariance(const std::vector<int>& photos,
                                          const std::vector<int>& parameters) const;

  // Collective, as EvaluatePhotos: the loss of `photos` at the current parameters without the
  // render's own variance, by batch (pixel p in batch p mod kLossBatches; the batches sum to
  // it): two renders of half the spp (at least 1) with independent seeds derived from the
  // current one, ρ̂ = (1/M) Σ (C₁ − Cref)(C₂ − Cref), whose expectation is (1/M) Σ (E[C] − Cref)²
  // while that of ρ also holds Var C. The same seed at two points gives common random numbers.
  // *finite becomes false when a term is not finite. The seed and spp are left as they were.
  std::array<double, kLossBatches> VarianceFreeBatchLoss(const std::vector<int>& photos,
                                                         bool* finite);

 private:
  void ForgetEvaluations() const { stored_.clear(); }
  // Chunks `chunks` (distinct) of a photo, in one image pass and one gradient pass over their
  // tiles: for each, its pixels' loss terms (row-major; batches by the pixel's index in the
  // photo), their gradient (physical only; its tiles' sums in tile order), its pixels'
  // renders in row-major order when requested, and its share of the passes' statistics.
  std::vector<PhotoEvaluation> EvaluateChunks(int photo, const std::vector<int>& chunks,
                                              bool gradient, bool keep_render) const;
  // The chunks of a photo, in chunk order, as one evaluation (∂ρ_i/∂u included).
  PhotoEvaluation CombineChunks(int photo, std::vector<PhotoEvaluation> chunks, bool gradient,
                                bool keep_render) const;

  SceneEvaluatorOptions options_;
  std::unique_ptr<Scene> scene_;  // stable address: the tracer refers to it
  ParameterLayout layout_;
  std::unique_ptr<VolumePathTracer> tracer_;
  std::vector<double> u_;
  double normaliser_ = 1;
  // EvaluatePhotos' results at the current state (photo index -> evaluation); cleared whenever
  // anything the loss depends on changes.
  mutable std::map<int, PhotoEvaluation> stored_;
};

}  // namespace ivory

#endif  // IVORY_SOLVER_SCENE_EVALUATOR_H_
