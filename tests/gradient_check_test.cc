// The analytic gradient pass against central differences of the same fixed-seed estimator
// (ARCHITECTURE.md §7): fixed-proposal sampling makes the image a smooth function of every
// parameter, and ceres::GradientChecker differentiates PhotoCostFunction numerically.
#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "model/constants.h"
#include "solver/photo_cost_function.h"
#include "solver/scene_evaluator.h"
#include "tests/test_scenes.h"

namespace ivory {
namespace {

using testing::LookAtCamera;
using testing::MakeBox;
using testing::MakeMedium;
using testing::MakeSphere;
using testing::StretchModes;

// Per-vertex spherical UVs around the origin.
void AddSphericalUvs(TriangleMesh* mesh) {
  mesh->uvs.clear();
  for (const auto& p : mesh->positions) {
    const Eigen::Vector3d d = p.normalized();
    mesh->uvs.push_back({std::atan2(d.y(), d.x()) / (2 * kPi) + 0.5, std::acos(d.z()) / kPi});
  }
}

struct SceneSpec {
  Medium enamel = MakeMedium(Rgb(0.4, 0.6, 0.9), Rgb(0.95, 0.93, 0.9), 0.6, -0.3, 0.8);
  Medium dentin = MakeMedium(Rgb(1.2, 1.5, 1.9), Rgb(0.85, 0.8, 0.7), 0.4, -0.2, 0.7);
  bool texture = false;
  bool gums = false;
  bool backdrop = true;
  double proposal_sigma_t = 0.4;
  int max_depth = 4;
};

// A sphere tooth (enamel r = 3, dentin r = 1.4 with three stretch modes) seen by a 16x16
// camera, lit by one point light, with an optional gums sphere overlapping it and a diffuse
// backdrop. The photo is the same scene rendered with another seed, so residuals have both
// signs.
Scene MakeScene(const SceneSpec& spec) {
  Scene scene;
  scene.render.spp = 2;
  scene.render.max_depth = spec.max_depth;
  scene.render.blend_scale = 0.3;
  scene.cameras.push_back(LookAtCamera("c", {0, 0, 40}, 16, 16, 80));
  PointLight light;
  light.name = "L";
  light.position = {25, -20, 45};
  light.intensity = Rgb::Constant(3e3);
  scene.lights.push_back(light);
  Tooth tooth;
  tooth.name = "t";
  tooth.enamel_mesh = MakeSphere(Eigen::Vector3d::Zero(), 3.0, 2);
  tooth.dentin_mesh = MakeSphere(Eigen::Vector3d(0.2, -0.1, 0.3), 1.4, 2);
  tooth.dentin_modes = StretchModes(tooth.dentin_mesh, 0.25);
  tooth.dentin_weights = Eigen::Vector3d(0.1, -0.2, 0.15);
  tooth.enamel = spec.enamel;
  tooth.dentin = spec.dentin;
  tooth.surface.absorption = Rgb(0.9, 0.85, 0.8);
  if (spec.texture) {
    AddSphericalUvs(&tooth.enamel_mesh);
    tooth.surface.texture.width = 3;
    tooth.surface.texture.height = 2;
    for (int i = 0; i < 6; ++i) {
      tooth.surface.texture.texels.push_back(Rgb(0.6 + 0.05 * i, 0.8 - 0.03 * i, 0.7));
    }
  }
  scene.teeth.push_back(tooth);
  if (spec.gums) {
    Gums gums;
    gums.name = "g";
    gums.mesh = MakeSphere(Eigen::Vector3d(0, -3.5, -0.5), 2.2, 2);
    gums.medium = MakeMedium(Rgb(1.5, 2.0, 2.5), Rgb(0.9, 0.6, 0.6), 0.5, -0.2, 0.9);
    gums.surface.absorption = Rgb(0.95, 0.9, 0.9);
    scene.gums.push_back(gums);
  }
  if (spec.backdrop) {
    DiffuseObject back;
    back.name = "back";
    back.albedo = Rgb(0.6, 0.5, 0.4);
    back.mesh = MakeBox({-20, -20, -12}, {20, 20, -8});
    scene.diffuse.push_back(back);
  }
  Photo photo;
  photo.camera = "c";
  photo.light = "L";
  photo.camera_index = 0;
  photo.light_index = 0;
  scene.images.push_back(photo);
  return scene;
}

SceneEvaluatorOptions FixedProposalOptions(const SceneSpec& spec) {
  SceneEvaluatorOptions o;
  o.render.fixed_proposal = true;
  o.render.proposal_sigma_t = spec.proposal_sigma_t;
  o.render.threads = 2;
  o.reuse_image_samples = true;  // the derivative of the very estimator that the image pass is
  return o;
}

// Fills the photo with a render of the same estimator under another seed.
Scene WithReferencePhoto(Scene scene, const SceneEvaluatorOptions& options) {
  std::string error;
  VolumePathTracer tracer(scene);
  RenderOptions r = options.render;
  r.seed = 99;
  r.spp = 8;
  const std::vector<Rgb> ref = tracer.RenderRadiance(0, 0, r);
  Photo& photo = scene.images[0];
  photo.image = Image(scene.cameras[0].width, scene.cameras[0].height, 3);
  for (size_t p = 0; p < ref.size(); ++p) {
    for (int c = 0; c < 3; ++c) photo.image.pixels[3 * p + c] = static_cast<float>(0.8 * ref[p][c]);
  }
  return scene;
}

// Runs ceres::GradientChecker on the photo's cost function and, in addition, checks every
// entry against the numeric one with a relative tolerance (GradientChecker alone also accepts
// small absolute errors, which for small Jacobians would hide real mistakes). Entries of
// blocks listed in `blocks` are checked; names of failing scalars are printed.
void CheckGradient(const Scene& scene, const SceneEvaluatorOptions& options,
                   const std::vector<std::string>& blocks, double tolerance = 1e-5) {
  SceneEvaluator evaluator(WithReferencePhoto(scene, options), options);
  PhotoCostFunction cost(&evaluator, 0);
  const ParameterLayout& layout = evaluator.layout();
  std::vector<double> u = evaluator.Unconstrained();
  std::vector<const double*> parameters;
  for (const ParameterBlock& b : layout.blocks()) parameters.push_back(u.data() + b.offset);

  ceres::NumericDiffOptions numeric;
  // GradientChecker differentiates with Ridders extrapolation from this initial step; the
  // estimator is smooth only piecewise on the scale of 1e-2 (mesh facets, the blend cut-off).
  numeric.ridders_relative_initial_step_size = 1e-4;
  // Blocks that are not under test are held constant (a zero-dimensional tangent space), so
  // that GradientChecker's own verdict covers exactly the blocks under test.
  auto wanted = [&blocks](const std::string& name) {
    return std::find(blocks.begin(), blocks.end(), name) != blocks.end();
  };
  std::vector<std::unique_ptr<ceres::Manifold>> owned;
  std::vector<const ceres::Manifold*> manifolds;
  for (const ParameterBlock& b : layout.blocks()) {
    if (wanted(b.name)) {
      owned.push_back(std::make_unique<ceres::EuclideanManifold<ceres::DYNAMIC>>(b.size));
    } else {
      std::vector<int> all(b.size);
      for (int i = 0; i < b.size; ++i) all[i] = i;
      owned.push_back(std::make_unique<ceres::SubsetManifold>(b.size, all));
    }
    manifolds.push_back(owned.back().get());
  }
  ceres::GradientChecker checker(&cost, &manifolds, numeric);
  ceres::GradientChecker::ProbeResults results;
  const bool ok = checker.Probe(parameters.data(), tolerance, &results);
  ASSERT_GT(results.residuals[0], 0);

  int checked = 0, nonzero = 0;
  for (size_t b = 0; b < layout.blocks().size(); ++b) {
    const ParameterBlock& block = layout.blocks()[b];
    const Eigen::MatrixXd& analytic = results.jacobians[b];
    const Eigen::MatrixXd& numeric_j = results.numeric_jacobians[b];
    if (!wanted(block.name)) continue;
    const double scale = std::max(analytic.cwiseAbs().maxCoeff(), 1e-300);
    for (int i = 0; i < block.size; ++i) {
      const double a = analytic(0, i), n = numeric_j(0, i);
      ++checked;
      if (std::abs(a) > 1e-6 * scale) ++nonzero;
      // Relative to the entry; entries far below the block's scale are held to the block's
      // scale (their numeric derivative is dominated by round-off of the step).
      EXPECT_LE(std::abs(a - n), tolerance * std::max(std::abs(a), 1e-3 * scale))
          << layout.name(block.offset + i) << ": analytic " << a << " numeric " << n;
    }
  }
  EXPECT_GT(checked, 0);
  EXPECT_GT(nonzero, 0) << "every checked derivative is zero: the scene tests nothing";
  // GradientChecker's own verdict, over every block.
  EXPECT_TRUE(ok) << results.error_log;
}

TEST(GradientCheckTest, EnamelDentinSurfaceAndBackdrop) {
  SceneSpec spec;
  const Scene scene = MakeScene(spec);
  CheckGradient(scene, FixedProposalOptions(spec),
                {"teeth[0].enamel", "teeth[0].dentin", "teeth[0].surface", "diffuse[0]"});
}

TEST(GradientCheckTest, AbsorptionTexture) {
  SceneSpec spec;
  spec.texture = true;
  CheckGradient(MakeScene(spec), FixedProposalOptions(spec), {"teeth[0].surface"});
}

TEST(GradientCheckTest, GumsMediumAndSurface) {
  SceneSpec spec;
  spec.gums = true;
  CheckGradient(MakeScene(spec), FixedProposalOptions(spec), {"gums[0].medium", "gums[0].surface"});
}

// §7 smooth scene 1: an absorbing tooth (α = 0, σt,e ≠ σt,d) before a diffuse backdrop: every
// contributing vertex is on the backdrop; only transmittance through D depends on c.
TEST(GradientCheckTest, DentinWeightsThroughTransmittance) {
  SceneSpec spec;
  spec.enamel = MakeMedium(Rgb(0.15, 0.2, 0.3), Rgb::Zero());
  spec.dentin = MakeMedium(Rgb(0.6, 0.9, 1.2), Rgb::Zero());
  spec.proposal_sigma_t = 0.02;
  spec.max_depth = 2;
  CheckGradient(MakeScene(spec), FixedProposalOptions(spec), {"teeth[0].dentin_weights"});
}

// §7 smooth scene 2: σt,e = σt,d with different albedo and phase: only the sigmoid blend
// depends on c.
TEST(GradientCheckTest, DentinWeightsThroughBlend) {
  SceneSpec spec;
  spec.enamel = MakeMedium(Rgb(0.8, 0.9, 1.0), Rgb(0.95, 0.93, 0.9), 0.7, -0.3, 0.8);
  spec.dentin = MakeMedium(Rgb(0.8, 0.9, 1.0), Rgb(0.6, 0.5, 0.4), 0.2, -0.1, 0.5);
  spec.backdrop = false;
  CheckGradient(MakeScene(spec), FixedProposalOptions(spec), {"teeth[0].dentin_weights"});
}

}  // namespace
}  // namespace ivory
