// Statistical checks of the gradient pass (ARCHITECTURE.md §5–§7) with the normal sampler:
//  1. the analytic derivative of an image's mean, averaged over independent seeds, agrees with a
//     central finite difference of high-sample renders within computed standard errors;
//  2. reusing the image pass's samples for the gradient pass biases the loss gradient by
//     2 Σ Cov(C, ∂C)/M, while independent seeds do not;
//  3. the gradient and Jacobian passes are bit-identical for any thread count, and the Jacobian
//     contracted with an adjoint is the gradient pass.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "data/scene_parameters.h"
#include "render/volume_path_tracer.h"
#include "solver/scene_evaluator.h"
#include "tests/sample_statistics.h"
#include "tests/test_scenes.h"

namespace ivory {
namespace {

using testing::ImageMean;
using testing::LookAtCamera;
using testing::MakeBox;
using testing::MakeMedium;
using testing::MakeSphereTooth;
using testing::MeanAndError;
using testing::Summarize;

class Stopwatch {
 public:
  double Seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// A sphere tooth (enamel radius 3 mm, dentin 1.5 mm) lit from behind by one point light
// (transillumination, so that extinction matters), in front of a Lambertian backdrop; the camera
// frames the sphere. Three dentin modes stretch the dentin by 50% along x, y or z at c_k = 1.
// With `equal_extinction` the dentin has the enamel's σt and a different albedo and phase: then
// moving the dentin changes only the sigmoid blend (ARCHITECTURE.md §7, scene 2).
// With `gums`, a gum sphere (its own scattering medium and boundary) overlaps the tooth's lower
// side, in view of the camera and on the light's side.
Scene SphereToothScene(bool equal_extinction, int width, int height, bool gums = false) {
  Scene scene;
  scene.render.seed = 1;
  scene.cameras.push_back(
      LookAtCamera("c", {0, 0, 30}, width, height, 4.6 * std::min(width, height)));
  PointLight light;
  light.name = "L";
  light.position = {0, -6, -6};
  light.intensity = Rgb::Constant(100);
  scene.lights.push_back(light);
  const Medium enamel = MakeMedium(Rgb(0.4, 0.5, 0.6), Rgb(0.9, 0.85, 0.8), 0.6, -0.3, 0.8);
  Medium dentin = MakeMedium(Rgb(0.9, 1.1, 1.3), Rgb(0.95, 0.9, 0.85), 0.2, -0.2, 0.6);
  if (equal_extinction) {
    dentin.sigma_t = enamel.sigma_t;
    dentin.albedo = Rgb(0.5, 0.4, 0.3);
  }
  scene.teeth.push_back(MakeSphereTooth(3, 1.5, enamel, dentin));
  Tooth& tooth = scene.teeth[0];
  tooth.surface.absorption = Rgb(0.9, 0.85, 0.8);
  for (int k = 0; k < 3; ++k) {
    TriangleMesh mode = tooth.dentin_mesh;
    for (Eigen::Vector3d& p : mode.positions) p[k] *= 1.5;
    tooth.dentin_modes.push_back(mode);
  }
  DiffuseObject backdrop;
  backdrop.name = "backdrop";
  backdrop.mesh = MakeBox({-15, -15, -12}, {15, 15, -10});
  backdrop.albedo = Rgb(0.5, 0.6, 0.7);
  scene.diffuse.push_back(backdrop);
  if (gums) {
    Gums g;
    g.name = "g";
    g.mesh = testing::MakeSphere(Eigen::Vector3d(0, -3.2, 0), 1.8, 2);
    g.medium = MakeMedium(Rgb(0.8, 1.2, 1.6), Rgb(0.95, 0.8, 0.75), 0.5, -0.2, 0.9);
    g.surface.absorption = Rgb(0.95, 0.9, 0.9);
    scene.gums.push_back(g);
  }
  return scene;
}

// Paths are cut at this many scattering vertices in every render of this file: G and the finite
// differences estimate derivatives of the same (truncated) expected image, and Russian roulette
// (from vertex 5 on) still acts.
constexpr int kMaxDepth = 8;

// Sets physical parameter i of `scene` to x0[i] + delta (everything else x0) and moves the
// dentin mesh the tracer renders.
void SetParameter(const std::vector<double>& x0, const ParameterLayout& layout, int i, double delta,
                  Scene* scene, VolumePathTracer* tracer) {
  std::vector<double> x = x0;
  x[i] += delta;
  UnpackParameters(x, layout, scene);
  for (size_t t = 0; t < scene->teeth.size(); ++t) {
    tracer->mutable_embree()->SetDentinWeights(t, scene->teeth[t].dentin_weights);
  }
}

// One derivative to check: parameter `index`, step h; the finite difference uses `pairs`
// independent seeds (the same seed for +h and −h) of `spp` samples per pixel.
struct DerivativeCase {
  int index;
  double h;
  // Finite differences of the fixed-proposal estimator (ARCHITECTURE.md §7): it estimates the
  // same expected image, but its paths do not move with the parameters, so its central
  // difference with common random numbers is smooth. The normal sampler's paths re-draw their
  // events when σt, g or the dentin change (a flight crosses a surface, a lobe choice flips)
  // and decorrelate, which would need ~10x more samples for the same error.
  bool fixed_proposal;
  int pairs;
  int spp;
};

struct DerivativeCheck {
  MeanAndError analytic, finite_difference;
  MeanAndError half_step_change;  // FD(h/2) − FD(h) on the first pairs
  double z = 0;
  double combined_se = 0;
};

// Analytic gradients of the image mean (adjoint 1/(3N) on every pixel and channel), one per seed.
std::vector<std::vector<double>> AnalyticGradients(
    const VolumePathTracer& tracer, const ParameterLayout& layout, int seeds, uint64_t first_seed,
    int spp, const GradientPassOptions& gradient_options = GradientPassOptions()) {
  const Camera& camera = tracer.scene().cameras[0];
  const int n = camera.width * camera.height;
  const std::vector<Rgb> adjoint(n, Rgb::Constant(1.0 / (3.0 * n)));
  RenderOptions options;
  options.stratified = false;  // independent numbers: see MeasureRenders
  options.spp = spp;
  options.max_depth = kMaxDepth;
  std::vector<std::vector<double>> gradients;
  for (int k = 0; k < seeds; ++k) {
    options.seed = first_seed + k;
    std::vector<double> g(layout.size(), 0.0);
    tracer.RenderGradient(0, 0, adjoint, layout, options, gradient_options, &g);
    gradients.push_back(g);
  }
  return gradients;
}

DerivativeCheck CheckDerivative(const DerivativeCase& c,
                                const std::vector<std::vector<double>>& analytic,
                                const ParameterLayout& layout, Scene* scene,
                                VolumePathTracer* tracer, uint64_t first_seed,
                                int half_step_pairs) {
  DerivativeCheck out;
  std::vector<double> g;
  for (const std::vector<double>& gk : analytic) g.push_back(gk[c.index]);
  out.analytic = Summarize(g);

  const std::vector<double> x0 = PackParameters(*scene, layout);
  RenderOptions options;
  options.stratified = false;  // independent numbers: see MeasureRenders
  options.spp = c.spp;
  options.max_depth = kMaxDepth;
  options.fixed_proposal = c.fixed_proposal;
  options.proposal_sigma_t = 0.5;
  // Light connections from the scattering vertices only: the pairs were sized for them (the
  // equiangular MIS estimates the same expected image, tests/equiangular_light_test.cc, but its
  // differences with common numbers measured ~1.5x the spread for the albedos).
  options.equiangular_light = false;
  auto mean_at = [&](double delta) {
    SetParameter(x0, layout, c.index, delta, scene, tracer);
    return ImageMean(tracer->RenderRadiance(0, 0, options));
  };
  std::vector<double> fd, half;
  for (int k = 0; k < c.pairs; ++k) {
    options.seed = first_seed + k;
    const double d = (mean_at(c.h) - mean_at(-c.h)) / (2 * c.h);
    fd.push_back(d);
    if (k < half_step_pairs) half.push_back((mean_at(c.h / 2) - mean_at(-c.h / 2)) / c.h - d);
  }
  SetParameter(x0, layout, c.index, 0.0, scene, tracer);
  out.finite_difference = Summarize(fd);
  if (half.size() > 1) out.half_step_change = Summarize(half);
  out.combined_se = std::hypot(out.analytic.se, out.finite_difference.se);
  out.z = (out.analytic.mean - out.finite_difference.mean) / out.combined_se;
  return out;
}

void Report(const std::string& name, const DerivativeCheck& r) {
  std::printf("%-30s G %+.5g ± %.2g (%.1f%%)  FD %+.5g ± %.2g  z %+.2f", name.c_str(),
              r.analytic.mean, r.analytic.se, 100 * r.analytic.se / std::abs(r.analytic.mean),
              r.finite_difference.mean, r.finite_difference.se, r.z);
  if (r.half_step_change.se > 0) {
    std::printf("  FD(h/2)-FD(h) %+.2g ± %.2g", r.half_step_change.mean, r.half_step_change.se);
  }
  std::printf("\n");
}

// |G − FD| < 3 sqrt(SE_G² + SE_FD²), and that tolerance is tight enough to mean something: a
// relative bias of `resolved` would lie beyond it (3 SE < resolved |FD|).
void ExpectAgreement(const std::string& name, const DerivativeCheck& r, double resolved = 0.3) {
  Report(name, r);
  EXPECT_LT(std::abs(r.z), 3.0) << name << ": G " << r.analytic.mean << " ± " << r.analytic.se
                                << ", FD " << r.finite_difference.mean << " ± "
                                << r.finite_difference.se << ", z " << r.z;
  EXPECT_LT(3 * r.combined_se, resolved * std::abs(r.finite_difference.mean))
      << name << ": the standard error is too large to resolve a bias of " << 100 * resolved
      << " %";
  // The central difference's truncation error, ≈ (4/3)(FD(h/2) − FD(h)), must be small next to
  // the statistical tolerance (it is not part of it).
  if (r.half_step_change.se > 0) {
    EXPECT_LT(std::abs(r.half_step_change.mean) - 4 * r.half_step_change.se, r.combined_se)
        << name << ": finite-difference step too large";
  }
}

// Every parameter group on a scene where boundary terms would exist (both media scatter with
// high albedo, σt,e ≠ σt,d; gums overlap the tooth): the mean analytic derivative of the image
// mean over independent seeds against central differences of the expected image mean, within 3
// combined standard errors. The dentin weights, whose estimator has a boundary term, have their
// own test below with the statistics to resolve a 10 % bias.
TEST(GradientStatisticsTest, EveryParameterGroupMatchesExpectedFiniteDifferences) {
  const Stopwatch watch;
  Scene scene = SphereToothScene(/*equal_extinction=*/false, 12, 12, /*gums=*/true);
  VolumePathTracer tracer(scene);
  const ParameterLayout layout = LayoutOf(scene);
  const std::vector<double> x0 = PackParameters(scene, layout);
  const auto analytic = AnalyticGradients(tracer, layout, 32, 100, 16);
  const double t_analytic = watch.Seconds();

  using P = MediumParameter;
  const int sigma_e = layout.ToothMedium(0, false, P::kSigmaT) + 0;
  const int albedo_e = layout.ToothMedium(0, false, P::kAlbedo) + 1;
  const int sigma_d = layout.ToothMedium(0, true, P::kSigmaT) + 2;
  const int albedo_d = layout.ToothMedium(0, true, P::kAlbedo) + 0;
  const int beta_e = layout.ToothMedium(0, false, P::kBeta) + 1;
  const int g1_e = layout.ToothMedium(0, false, P::kG1) + 0;
  const int g2_e = layout.ToothMedium(0, false, P::kG2) + 2;
  const int absorption = layout.ToothAbsorption(0) + 0;
  const int gums_sigma = layout.GumsMedium(0, P::kSigmaT) + 1;
  const int gums_albedo = layout.GumsMedium(0, P::kAlbedo) + 0;
  const int gums_g1 = layout.GumsMedium(0, P::kG1) + 2;
  const int gums_absorption = layout.GumsAbsorption(0) + 1;
  const int backdrop = layout.DiffuseAlbedo(0) + 1;
  auto step = [&](int i, double relative) { return relative * std::abs(x0[i]); };
  // Normal-sampling finite differences where the normal sampler's paths barely move (albedos,
  // absorption: only Russian roulette decisions change) and for β and g, where they beat the
  // fixed-proposal estimator's isotropic directions; for g1's 5% step the truncation error,
  // measured with fixed-proposal FD(h/2) − FD(h), is ~0.5%, a tenth of the tolerance. The
  // weaker phase parameters (enamel g2: lobe weight 0.2; the gums' g1) take steps of 0.15.
  const DerivativeCase cases[] = {
      {sigma_e, step(sigma_e, 0.02), true, 32, 24},
      {albedo_e, step(albedo_e, 0.02), false, 32, 4},
      {sigma_d, step(sigma_d, 0.02), true, 32, 32},
      {albedo_d, step(albedo_d, 0.02), false, 32, 8},
      {beta_e, 0.05, false, 32, 32},
      {g1_e, step(g1_e, 0.05), false, 32, 24},
      {g2_e, 0.15, false, 32, 192},
      {absorption, step(absorption, 0.02), false, 32, 2},
      {gums_sigma, step(gums_sigma, 0.02), true, 32, 32},
      {gums_albedo, step(gums_albedo, 0.02), false, 32, 4},
      {gums_g1, 0.15, false, 32, 48},
      {gums_absorption, step(gums_absorption, 0.02), false, 32, 4},
      {backdrop, step(backdrop, 0.02), false, 32, 2},
  };
  for (const DerivativeCase& c : cases) {
    ExpectAgreement(layout.name(c.index), CheckDerivative(c, analytic, layout, &scene, &tracer,
                                                          5000, c.fixed_proposal ? 3 : 0));
  }
  std::printf("analytic %.2f s, total %.2f s\n", t_analytic, watch.Seconds());
}

TEST(GradientStatisticsTest, DentinWeightsMatchFiniteDifferencesWhereOnlyTheBlendMoves) {
  const Stopwatch watch;
  Scene scene = SphereToothScene(/*equal_extinction=*/true, 12, 12);
  VolumePathTracer tracer(scene);
  const ParameterLayout layout = LayoutOf(scene);
  const auto analytic = AnalyticGradients(tracer, layout, 32, 100, 16);
  const int index = layout.ToothDentinWeights(0);  // stretches the dentin along x
  ExpectAgreement(layout.name(index), CheckDerivative({index, 0.02, true, 32, 48}, analytic, layout,
                                                      &scene, &tracer, 5000, 3));

  std::printf("total %.2f s\n", watch.Seconds());
}

// Where σt,e ≠ σt,d and both media scatter, σs jumps at D and moving D changes the medium of the
// vertices it sweeps past: the interface term (ARCHITECTURE.md §5). A fixed-seed finite
// difference cannot see it (§7), so this compares expectations: the mean analytic derivative of
// the image mean over independent seeds against central differences of the expected image mean
// (fixed-proposal renders, one common seed per ± pair; a step of 0.3, large enough that the rare
// swept vertices average out, small enough that FD(h/2) − FD(h) is within its noise). The
// statistics resolve a 10 % bias in each weight; without the interface term the derivative is
// 2.4x the expected one, and the check must say so.
TEST(GradientStatisticsTest, DentinWeightsMatchExpectedFiniteDifferencesAcrossTheSigmaTJump) {
  const Stopwatch watch;
  constexpr int kSeeds = 160, kSpp = 16;        // analytic: 160 x 16 spp x 576 pixels
  constexpr int kPairs = 256, kPairSpp = 32;    // finite differences
  constexpr int kHalfStepPairs = 16;
  constexpr double kStep = 0.3;
  Scene scene = SphereToothScene(/*equal_extinction=*/false, 24, 24);  // 4 tiles: 2 threads
  VolumePathTracer tracer(scene);
  const ParameterLayout layout = LayoutOf(scene);
  const auto analytic = AnalyticGradients(tracer, layout, kSeeds, 100, kSpp);
  GradientPassOptions without;
  without.dentin_interface_term = false;
  const auto analytic_without = AnalyticGradients(tracer, layout, kSeeds, 100, kSpp, without);
  std::printf("analytic passes %.2f s\n", watch.Seconds());
  for (int k = 0; k < 3; ++k) {
    const int index = layout.ToothDentinWeights(0) + k;
    const DerivativeCheck with = CheckDerivative({index, kStep, true, kPairs, kPairSpp}, analytic,
                                                 layout, &scene, &tracer, 5000, kHalfStepPairs);
    ExpectAgreement(layout.name(index), with, /*resolved=*/0.1);
    DerivativeCheck omitted = with;
    std::vector<double> g;
    for (const std::vector<double>& gk : analytic_without) g.push_back(gk[index]);
    omitted.analytic = Summarize(g);
    omitted.combined_se = std::hypot(omitted.analytic.se, omitted.finite_difference.se);
    omitted.z = (omitted.analytic.mean - omitted.finite_difference.mean) / omitted.combined_se;
    std::printf("  without the interface term: ");
    Report(layout.name(index), omitted);
    EXPECT_GT(std::abs(omitted.z), 3.0)
        << layout.name(index) << ": the check cannot see the bias of the omitted interface term";
  }
  std::printf("total %.2f s\n", watch.Seconds());
}

// ---- 2. The bias of shared samples (ARCHITECTURE.md §6).
//
// One photo whose reference is a high-sample render of the expected image at x: the true
// gradient of ρ(x) = Σ (E[C](x) − Cref)²/M is then ≈ 0. With an independent gradient stream the
// estimated gradient averages to it; reusing the image pass's samples adds 2 Σ Cov(C, ∂C)/M,
// which is predicted here from per-pixel covariances of (C, ∂C) over other seeds.
TEST(GradientStatisticsTest, SharedSamplesBiasTheGradientIndependentSeedsDoNot) {
  const Stopwatch watch;
  // The bias is Cov/spp and the spread of one estimate ~1/spp too, so the separation grows with
  // seeds only: one sample per pixel, many seeds.
  constexpr int kSpp = 1;
  constexpr int kSeeds = 800;
  constexpr int kReferenceSpp = 2048;
  Scene scene = SphereToothScene(/*equal_extinction=*/false, 8, 8);
  const int n = 64;
  Photo photo;
  photo.camera = "c";
  photo.light = "L";
  photo.camera_index = 0;
  photo.light_index = 0;
  photo.image = Image(8, 8, 3);
  {
    VolumePathTracer tracer(scene);
    RenderOptions options;
    options.stratified = false;  // independent numbers: see MeasureRenders
    options.spp = kReferenceSpp;
    options.max_depth = kMaxDepth;
    options.seed = 777;
    const std::vector<Rgb> reference = tracer.RenderRadiance(0, 0, options);
    for (int p = 0; p < n; ++p) {
      for (int c = 0; c < 3; ++c) photo.image.pixels[3 * p + c] = float(reference[p][c]);
    }
  }
  scene.images.push_back(photo);

  SceneEvaluatorOptions options;
  options.render.spp = kSpp;
  options.render.max_depth = kMaxDepth;
  SceneEvaluator independent(scene, options);
  options.reuse_image_samples = true;
  SceneEvaluator shared(scene, options);
  const ParameterLayout& layout = independent.layout();
  const double m = independent.normaliser();
  ASSERT_EQ(m, 3.0 * n);

  const int parameters[] = {layout.ToothMedium(0, false, MediumParameter::kAlbedo) + 1,
                            layout.ToothMedium(0, false, MediumParameter::kSigmaT) + 0};
  std::vector<std::vector<double>> g_independent(2), g_shared(2);
  for (int k = 0; k < kSeeds; ++k) {
    independent.set_seed(1 + k);
    shared.set_seed(1 + k);
    const PhotoEvaluation a = independent.EvaluatePhoto(0, true);
    const PhotoEvaluation b = shared.EvaluatePhoto(0, true);
    for (int j = 0; j < 2; ++j) {
      g_independent[j].push_back(a.gradient_u[parameters[j]]);
      g_shared[j].push_back(b.gradient_u[parameters[j]]);
    }
  }

  // Per pixel-channel samples of (C, ∂C/∂x) from the same paths, over seeds not used above.
  VolumePathTracer tracer(independent.scene());
  RenderOptions render;
  render.stratified = false;  // independent numbers: see MeasureRenders
  render.spp = kSpp;
  render.max_depth = kMaxDepth;
  GradientPassOptions reuse;
  reuse.reuse_image_samples = true;
  std::vector<Eigen::MatrixXd> c_samples(2, Eigen::MatrixXd(3 * n, kSeeds));
  std::vector<Eigen::MatrixXd> d_samples(2, Eigen::MatrixXd(3 * n, kSeeds));
  Eigen::MatrixXd radiance(3 * n, kSeeds);
  for (int k = 0; k < kSeeds; ++k) {
    render.seed = 10001 + k;
    const std::vector<Rgb> c = tracer.RenderRadiance(0, 0, render);
    const Eigen::MatrixXd jacobian = tracer.RenderJacobian(0, 0, layout, render, reuse);
    for (int p = 0; p < n; ++p) {
      for (int ch = 0; ch < 3; ++ch) radiance(3 * p + ch, k) = c[p][ch];
    }
    for (int j = 0; j < 2; ++j) d_samples[j].col(k) = jacobian.col(parameters[j]);
  }
  const Eigen::VectorXd c_mean = radiance.rowwise().mean();
  const Eigen::MatrixXd c_centred = radiance.colwise() - c_mean;
  const std::vector<double> u = independent.Unconstrained();

  for (int j = 0; j < 2; ++j) {
    const int i = parameters[j];
    const double dx_du = PhysicalDerivative(layout.kind(i), u[i]);
    const Eigen::VectorXd d_mean = d_samples[j].rowwise().mean();
    const Eigen::MatrixXd d_centred = d_samples[j].colwise() - d_mean;
    // Predicted bias 2 Σ Cov(C, ∂C)/M (in u), one term per seed.
    std::vector<double> bias_terms(kSeeds);
    for (int k = 0; k < kSeeds; ++k) {
      bias_terms[k] =
          2.0 / m * dx_du * c_centred.col(k).dot(d_centred.col(k)) * kSeeds / (kSeeds - 1.0);
    }
    const MeanAndError predicted = Summarize(bias_terms);
    // Cref carries its own noise, Var(C)/Nref per cell: the true gradient is then
    // 2 Σ (E[C] − Cref) ∂E[C]/M, zero mean with this standard deviation.
    double residual_var = 0;
    for (int r = 0; r < 3 * n; ++r) {
      const double path_var = c_centred.row(r).squaredNorm() / (kSeeds - 1) * kSpp;
      residual_var += path_var / kReferenceSpp * d_mean[r] * d_mean[r];
    }
    const double residual_sd = 2.0 / m * std::abs(dx_du) * std::sqrt(residual_var);

    const MeanAndError a = Summarize(g_independent[j]);
    const MeanAndError b = Summarize(g_shared[j]);
    const double tol_a = std::hypot(a.se, residual_sd);
    const double tol_b = std::hypot(b.se, residual_sd);
    const double tol_ab =
        std::sqrt(b.se * b.se + predicted.se * predicted.se + residual_sd * residual_sd);
    std::printf(
        "%s (u): independent %+.4g ± %.2g (z %+.2f), shared %+.4g ± %.2g (%.1f SE from 0), "
        "predicted bias %+.4g ± %.2g (z %+.2f), Cref noise sd %.2g\n",
        layout.name(i).c_str(), a.mean, a.se, a.mean / tol_a, b.mean, b.se,
        std::abs(b.mean) / tol_b, predicted.mean, predicted.se, (b.mean - predicted.mean) / tol_ab,
        residual_sd);
    EXPECT_LT(std::abs(a.mean), 4 * tol_a) << layout.name(i) << ": independent seeds are biased";
    EXPECT_GT(std::abs(b.mean), 6 * tol_b) << layout.name(i) << ": no bias from shared samples";
    EXPECT_LT(std::abs(b.mean - predicted.mean), 4 * tol_ab)
        << layout.name(i) << ": shared-sample bias differs from 2 Cov(C, dC)/M";
    // The independent check must be able to see a bias of this size.
    EXPECT_GT(std::abs(predicted.mean), 6 * tol_a);
  }
  std::printf("total %.2f s\n", watch.Seconds());
}

// ---- 3. Determinism and the Jacobian pass.

TEST(GradientStatisticsTest, GradientAndJacobianAreThreadCountInvariantAndAgree) {
  // 40 x 24 pixels: six 16 x 16 tiles, so that two threads really split the work.
  Scene scene = SphereToothScene(/*equal_extinction=*/false, 40, 24);
  VolumePathTracer tracer(scene);
  const ParameterLayout layout = LayoutOf(scene);
  const int n = 40 * 24;
  // A different weight per pixel and channel, none zero (zero-adjoint pixels are skipped).
  std::vector<Rgb> adjoint(n);
  for (int p = 0; p < n; ++p) {
    adjoint[p] = Rgb(1 + (p % 7), 2 + (p % 5), 3 + (p % 3)) / (3.0 * n);
  }
  RenderOptions options;
  options.stratified = false;  // independent numbers: see MeasureRenders
  options.spp = 2;
  options.max_depth = kMaxDepth;
  options.seed = 3;
  auto gradient = [&](int threads, uint64_t seed) {
    RenderOptions o = options;
    o.threads = threads;
    o.seed = seed;
    std::vector<double> g(layout.size(), 0.0);
    tracer.RenderGradient(0, 0, adjoint, layout, o, GradientPassOptions(), &g);
    return g;
  };
  auto jacobian = [&](int threads, uint64_t seed) {
    RenderOptions o = options;
    o.threads = threads;
    o.seed = seed;
    return tracer.RenderJacobian(0, 0, layout, o, GradientPassOptions());
  };
  const std::vector<double> g1 = gradient(1, 3), g2 = gradient(2, 3), g_other = gradient(2, 4);
  EXPECT_EQ(g1, g2);
  EXPECT_NE(g1, g_other);
  const Eigen::MatrixXd j1 = jacobian(1, 3), j2 = jacobian(2, 3), j_other = jacobian(2, 4);
  EXPECT_TRUE(j1 == j2) << "Jacobian differs between 1 and 2 threads";
  EXPECT_FALSE(j1 == j_other);

  // Σ_rows w_r J_r = gradient pass with adjoint w (same seed and stream), to 1e-12 of the
  // magnitude Σ |w_r J_r,i| (the two sum in different orders).
  int nonzero = 0;
  for (int i = 0; i < layout.size(); ++i) {
    double contracted = 0, magnitude = 0;
    for (int p = 0; p < n; ++p) {
      for (int c = 0; c < 3; ++c) {
        contracted += adjoint[p][c] * j1(3 * p + c, i);
        magnitude += std::abs(adjoint[p][c] * j1(3 * p + c, i));
      }
    }
    EXPECT_LE(std::abs(contracted - g1[i]), 1e-12 * magnitude)
        << layout.name(i) << ": Jacobian " << contracted << " gradient " << g1[i];
    if (magnitude > 0) ++nonzero;
  }
  // Every parameter of this scene is touched (the gums block does not exist here).
  EXPECT_EQ(nonzero, layout.size());
}

}  // namespace
}  // namespace ivory
