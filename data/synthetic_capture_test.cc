#include "data/synthetic_capture.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "data/capture_rig.h"
#include "data/image.h"
#include "data/jaw_layout.h"
#include "data/mesh.h"
#include "data/scene.h"
#include "data/tooth_geometry.h"
#include "model/literature.h"
#include "tests/test_util.h"

namespace ivory {
namespace {

void ExpectRgbEq(const Rgb& a, const Rgb& b) {
  for (int c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(a[c], b[c]) << "channel " << c;
}

void ExpectMediumEq(const Medium& a, const Medium& b) {
  ExpectRgbEq(a.sigma_t, b.sigma_t);
  ExpectRgbEq(a.albedo, b.albedo);
  ExpectRgbEq(a.phase.beta, b.phase.beta);
  ExpectRgbEq(a.phase.g1, b.phase.g1);
  ExpectRgbEq(a.phase.g2, b.phase.g2);
}

Scene Build(const SyntheticCaptureOptions& o, Scene* truth = nullptr) {
  Scene capture, t;
  std::string error;
  EXPECT_TRUE(BuildSyntheticCapture(o, &capture, &t, &error)) << error;
  if (truth != nullptr) *truth = t;
  return capture;
}

// Fraction of `mesh`'s vertices in front of the camera and inside its frame.
double FractionInFrame(const Camera& cam, const TriangleMesh& mesh) {
  int in = 0;
  for (const Eigen::Vector3d& p : mesh.positions) {
    const Eigen::Vector3d q = ToCamera(cam, p);
    if (q.z() <= 0) continue;
    const Eigen::Vector2d px = ProjectToPixel(cam, q);
    if (px.x() >= 0 && px.x() < cam.width && px.y() >= 0 && px.y() < cam.height) ++in;
  }
  return double(in) / mesh.num_vertices();
}

// Independent check of the rasteriser: does the ray through the pixel centre hit `mesh`?
bool RayHitsMesh(const Camera& cam, double u, double v, const TriangleMesh& mesh) {
  const Eigen::Matrix3d R = cam.world_to_camera.leftCols<3>();
  const Eigen::Vector3d o = -R.transpose() * cam.world_to_camera.col(3);
  const Eigen::Vector3d d =
      R.transpose() * Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
  for (const Eigen::Vector3i& t : mesh.triangles) {  // Moller-Trumbore
    const Eigen::Vector3d a = mesh.positions[t[0]];
    const Eigen::Vector3d e1 = mesh.positions[t[1]] - a, e2 = mesh.positions[t[2]] - a;
    const Eigen::Vector3d pv = d.cross(e2);
    const double det = e1.dot(pv);
    if (std::abs(det) < 1e-14) continue;
    const Eigen::Vector3d tv = o - a;
    const double b1 = tv.dot(pv) / det;
    if (b1 < 0 || b1 > 1) continue;
    const Eigen::Vector3d qv = tv.cross(e1);
    const double b2 = d.dot(qv) / det;
    if (b2 < 0 || b1 + b2 > 1) continue;
    if (e2.dot(qv) / det > 0) return true;
  }
  return false;
}

TEST(SyntheticCaptureTest, SingleToothCaptureHasLiteratureStartAndPerturbedTruth) {
  SyntheticCaptureOptions o;
  Scene truth;
  const Scene capture = Build(o, &truth);
  ASSERT_EQ(capture.teeth.size(), 1u);
  EXPECT_EQ(capture.teeth[0].name, "11");
  EXPECT_TRUE(capture.gums.empty());
  ASSERT_EQ(capture.diffuse.size(), 1u);
  EXPECT_EQ(capture.diffuse[0].name, "backdrop");
  ExpectRgbEq(truth.diffuse[0].albedo, Rgb::Constant(0.5));
  ASSERT_EQ(capture.cameras.size(), 3u);
  EXPECT_EQ(capture.cameras[0].name, "center");
  EXPECT_EQ(capture.cameras[1].name, "left");
  EXPECT_EQ(capture.cameras[2].name, "right");
  ASSERT_EQ(capture.lights.size(), 54u);
  EXPECT_EQ(capture.lights.front().name, "L00");
  EXPECT_EQ(capture.lights.back().name, "L53");
  ASSERT_EQ(capture.images.size(), 3u * 54u);
  EXPECT_EQ(capture.images[1].file, "photos/center_L01.exr");
  EXPECT_EQ(capture.images[1].mask_file, "masks/center.png");
  EXPECT_EQ(capture.images.back().file, "photos/right_L53.exr");
  EXPECT_EQ(capture.render.spp, 64);
  EXPECT_EQ(capture.cameras[0].width, 128);
  EXPECT_EQ(capture.cameras[0].height, 96);

  const Tooth& start = capture.teeth[0];
  ExpectMediumEq(start.enamel, LiteratureEnamel());
  ExpectMediumEq(start.dentin, LiteratureDentin());
  EXPECT_EQ(start.dentin_weights, Eigen::Vector3d::Zero());
  EXPECT_DOUBLE_EQ(start.surface.eta, kEnamelEta);

  const Tooth& t = truth.teeth[0];
  const Eigen::Vector3d base(0.3, -0.2, 0.4);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(t.dentin_weights[k], base[k], 0.1 + 1e-12);
  const Medium lit = LiteratureEnamel();
  for (int c = 0; c < 3; ++c) {
    const double ratio = t.enamel.sigma_t[c] / lit.sigma_t[c];
    EXPECT_GE(ratio, std::exp(-0.2) - 1e-12);
    EXPECT_LE(ratio, std::exp(0.2) + 1e-12);
    EXPECT_NE(t.enamel.sigma_t[c], lit.sigma_t[c]);
    EXPECT_GT(t.enamel.albedo[c], 0.0);
    EXPECT_LT(t.enamel.albedo[c], 1.0);
    EXPECT_GE(t.surface.absorption[c], 0.92);
    EXPECT_LE(t.surface.absorption[c], 1.0);
  }
  // Same geometry in both.
  EXPECT_EQ(t.enamel_mesh.positions, start.enamel_mesh.positions);
  EXPECT_EQ(t.dentin_modes[2].positions, start.dentin_modes[2].positions);
}

TEST(SyntheticCaptureTest, TransilluminationCaptureHasNoBackdropAndLightsBehind) {
  SyntheticCaptureOptions o;
  o.lights = 14;
  o.full_sphere_lights = true;
  o.backdrop = false;
  const Scene capture = Build(o);
  EXPECT_TRUE(capture.diffuse.empty());
  ASSERT_EQ(capture.teeth.size(), 1u);
  int behind = 0;
  for (const PointLight& l : capture.lights) behind += l.position.z() < 0;
  EXPECT_EQ(behind, 7);
  // The cameras frame the tooth as with the backdrop.
  const Scene frontal = Build(SyntheticCaptureOptions());
  EXPECT_EQ(capture.cameras[0].fx, frontal.cameras[0].fx);
}

TEST(SyntheticCaptureTest, TruthIsAFunctionOfTheSeed) {
  SyntheticCaptureOptions o;
  o.lights = 3;
  Scene t1, t2, t3;
  Build(o, &t1);
  Build(o, &t2);
  o.seed = 2;
  Build(o, &t3);
  ExpectMediumEq(t1.teeth[0].enamel, t2.teeth[0].enamel);
  EXPECT_EQ(t1.teeth[0].dentin_weights, t2.teeth[0].dentin_weights);
  EXPECT_NE(t1.teeth[0].enamel.sigma_t[0], t3.teeth[0].enamel.sigma_t[0]);
  EXPECT_NE(t1.teeth[0].dentin_weights, t3.teeth[0].dentin_weights);
  EXPECT_EQ(t3.render.seed, 2u);
}

TEST(SyntheticCaptureTest, PerturbationUniformIsUniformOnMinusOneOne) {
  // Mean 0 and variance 1/3 within a few standard errors over many streams.
  const int n = 20000;
  double sum = 0, sum2 = 0, lo = 1, hi = -1;
  for (int i = 0; i < n; ++i) {
    const double u = PerturbationUniform(7, i, i % 5, i % 3);
    sum += u;
    sum2 += u * u;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 5 * std::sqrt(1.0 / 3.0 / n));
  // Var of u^2 for uniform[-1,1] is 1/5 - 1/9 = 4/45.
  EXPECT_NEAR(var, 1.0 / 3.0, 5 * std::sqrt(4.0 / 45.0 / n));
  EXPECT_GE(lo, -1.0);
  EXPECT_LT(hi, 1.0);
  EXPECT_LT(lo, -0.99);
  EXPECT_GT(hi, 0.99);
}

TEST(SyntheticCaptureTest, PerturbedMediaStayValid) {
  Medium m;
  m.albedo = Rgb(0.0, 0.5, 1.0);
  m.phase.beta = Rgb(0.0, 1.0, 0.5);
  m.phase.g1 = Rgb(0.94, -0.94, 0.0);
  for (uint64_t stream = 0; stream < 50; ++stream) {
    const Medium p = PerturbMedium(m, 3, stream);
    for (int c = 0; c < 3; ++c) {
      EXPECT_GT(p.sigma_t[c], 0.0);
      EXPECT_GE(p.albedo[c], 0.0);
      EXPECT_LE(p.albedo[c], 1.0);
      EXPECT_GE(p.phase.beta[c], 0.0);
      EXPECT_LE(p.phase.beta[c], 1.0);
      EXPECT_GT(p.phase.g1[c], -1.0);
      EXPECT_LT(p.phase.g1[c], 1.0);
    }
    EXPECT_EQ(p.albedo[0], 0.0);  // kappa = 0 stays 0
    // Relative change of kappa within exp(+-0.2).
    const double kappa = -std::log10(1 - 0.5), k2 = -std::log10(1 - p.albedo[1]);
    EXPECT_LE(std::abs(std::log(k2 / kappa)), 0.2 + 1e-9);
  }
}

TEST(SyntheticCaptureTest, LightsOnTheFrontalHemisphereAtOneMetre) {
  RigOptions rig;
  const Eigen::Vector3d target(1, -2, -3);
  std::vector<PointLight> lights;
  std::string error;
  ASSERT_TRUE(MakeLights(rig, target, &lights, &error)) << error;
  ASSERT_EQ(lights.size(), 54u);
  std::set<std::string> names;
  double mean_cos = 0;
  Eigen::Vector3d mean_dir = Eigen::Vector3d::Zero();
  for (const PointLight& l : lights) {
    names.insert(l.name);
    const Eigen::Vector3d d = l.position - target;
    EXPECT_NEAR(d.norm(), 1000.0, 1e-9);
    EXPECT_GT(d.z(), 0.0);
    mean_cos += d.z() / d.norm() / lights.size();
    mean_dir += d / d.norm() / lights.size();
    // I = 0.4 pi r^2 / 0.3: radiance 0.4 on a facing Lambertian surface of albedo 0.3.
    EXPECT_NEAR(l.intensity[0], 0.4 * M_PI * 1e6 / 0.3, 1e-6);
  }
  EXPECT_EQ(names.size(), 54u);
  // Uniform over the hemisphere: E[cos theta] = 1/2, no sideways bias.
  EXPECT_NEAR(mean_cos, 0.5, 0.01);
  EXPECT_LT(std::hypot(mean_dir.x(), mean_dir.y()), 0.05);
  rig.lights = 0;
  EXPECT_FALSE(MakeLights(rig, target, &lights, &error));
  EXPECT_NE(error.find("lights"), std::string::npos);
}

TEST(SyntheticCaptureTest, FullSphereLightsAlternateBetweenTheHemispheres) {
  RigOptions rig;
  rig.full_sphere = true;
  rig.lights = 14;
  const Eigen::Vector3d target(1, -2, -3);
  std::vector<PointLight> lights;
  std::string error;
  ASSERT_TRUE(MakeLights(rig, target, &lights, &error)) << error;
  ASSERT_EQ(lights.size(), 14u);
  // The same 14 spiral points as a permutation: cos(theta) takes each value 1 - (2j + 1)/14
  // exactly once; uniform over the sphere (mean direction 0).
  std::set<long> seen;
  Eigen::Vector3d mean_dir = Eigen::Vector3d::Zero();
  for (const PointLight& l : lights) {
    const Eigen::Vector3d d = (l.position - target) / 1000.0;
    EXPECT_NEAR(d.norm(), 1.0, 1e-12);
    const double j = ((1.0 - d.z()) * 14 - 1) / 2;
    EXPECT_NEAR(j, std::round(j), 1e-9);
    seen.insert(std::lround(j));
    mean_dir += d / 14.0;
  }
  EXPECT_EQ(seen.size(), 14u);
  EXPECT_LT(mean_dir.norm(), 0.1);
  // Any leading run of lights lights the tooth from both sides: the first 9 (the study's
  // fitted lights) and the last 5 (its held-out ones) each have lights behind and in front.
  auto count_behind = [&](int begin, int end) {
    int n = 0;
    for (int i = begin; i < end; ++i) n += lights[i].position.z() < target.z();
    return n;
  };
  EXPECT_GE(count_behind(0, 9), 3);
  EXPECT_LE(count_behind(0, 9), 6);
  EXPECT_GE(count_behind(9, 14), 2);
  EXPECT_LE(count_behind(9, 14), 3);
}

TEST(SyntheticCaptureTest, LookAtIsAnOpenCvRotation) {
  const Eigen::Vector3d eye(0, 0, 300), target(0, 0, 0);
  const Eigen::Matrix<double, 3, 4> m = LookAt(eye, target);
  const Eigen::Matrix3d R = m.leftCols<3>();
  EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  // Camera x = world x, camera y (down) = world -y, forward = world -z; the target is 300 ahead.
  EXPECT_LT((R.row(0).transpose() - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  EXPECT_LT((R.row(1).transpose() + Eigen::Vector3d::UnitY()).norm(), 1e-12);
  EXPECT_LT((m * Eigen::Vector4d(0, 0, 0, 1) - Eigen::Vector3d(0, 0, 300)).norm(), 1e-12);
  // An oblique eye: the target still lies on the optical axis.
  const Eigen::Vector3d eye2(-120, 40, 250);
  const Eigen::Matrix<double, 3, 4> m2 = LookAt(eye2, target);
  const Eigen::Vector3d q = m2 * Eigen::Vector4d(0, 0, 0, 1);
  EXPECT_NEAR(q.x(), 0, 1e-9);
  EXPECT_NEAR(q.y(), 0, 1e-9);
  EXPECT_NEAR(q.z(), eye2.norm(), 1e-9);
  // A point above the target (world +y) appears above the centre (smaller image y).
  EXPECT_LT((m2 * Eigen::Vector4d(0, 10, 0, 1)).y(), 0.0);
}

TEST(SyntheticCaptureTest, CamerasFrameTheSingleTooth) {
  const Scene s = Build(SyntheticCaptureOptions());
  const Camera& center = s.cameras[0];
  // The tooth is symmetric in x: the centre camera's principal point is centred in x.
  EXPECT_NEAR(center.cx, 64.0, 1e-9);
  EXPECT_NEAR(center.cy, 48.0, 3.0);
  for (const Camera& cam : s.cameras) {
    SCOPED_TRACE(cam.name);
    EXPECT_DOUBLE_EQ(FractionInFrame(cam, s.teeth[0].enamel_mesh), 1.0);
    // Camera centre ~280 mm from the tooth, about level with it.
    const Eigen::Matrix3d R = cam.world_to_camera.leftCols<3>();
    const Eigen::Vector3d eye = -R.transpose() * cam.world_to_camera.col(3);
    EXPECT_NEAR(eye.norm(), 280.0, 5.0);
    EXPECT_GT(eye.z(), 200.0);
  }
  // The tooth's projection is centred in every frame and spans `fill` (0.85) of the frame in
  // the limiting direction of the limiting camera.
  double worst = 0;
  for (const Camera& cam : s.cameras) {
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    for (const Eigen::Vector3d& p : s.teeth[0].enamel_mesh.positions) {
      const Eigen::Vector2d px = ProjectToPixel(cam, ToCamera(cam, p));
      lo = lo.cwiseMin(px);
      hi = hi.cwiseMax(px);
    }
    EXPECT_NEAR(0.5 * (lo.x() + hi.x()), 64.0, 1e-6);
    EXPECT_NEAR(0.5 * (lo.y() + hi.y()), 48.0, 1e-6);
    worst = std::max({worst, (hi.x() - lo.x()) / 128.0, (hi.y() - lo.y()) / 96.0});
  }
  EXPECT_NEAR(worst, 0.85, 1e-9);
  // Left camera on the -x side, right on +x, at ~27.5 degrees.
  auto eye_of = [](const Camera& c) {
    return Eigen::Vector3d(-c.world_to_camera.leftCols<3>().transpose() * c.world_to_camera.col(3));
  };
  EXPECT_LT(eye_of(s.cameras[1]).x(), -100.0);
  EXPECT_GT(eye_of(s.cameras[2]).x(), 100.0);
  EXPECT_NEAR(std::atan2(eye_of(s.cameras[2]).x(), eye_of(s.cameras[2]).z()) * 180 / M_PI, 27.5,
              0.5);
  // The tooth fills most of the frame height (it is taller than wide).
  double ymin = 1e300, ymax = -1e300;
  for (const Eigen::Vector3d& p : s.teeth[0].enamel_mesh.positions) {
    const Eigen::Vector2d px = ProjectToPixel(center, ToCamera(center, p));
    ymin = std::min(ymin, px.y());
    ymax = std::max(ymax, px.y());
  }
  EXPECT_GT((ymax - ymin) / center.height, 0.75);
  // Crown (world -y) at the bottom of the picture.
  const Eigen::Vector2d crown = ProjectToPixel(center, ToCamera(center, {0, -10, 0}));
  EXPECT_GT(crown.y(), center.cy);
}

TEST(SyntheticCaptureTest, MaskMatchesRayCasting) {
  SyntheticCaptureOptions o;
  o.lights = 1;
  o.width = 64;
  o.height = 48;
  const Scene s = Build(o);
  for (int c = 0; c < 3; ++c) {
    SCOPED_TRACE(s.cameras[c].name);
    const Image mask = RasteriseMask(s, c);
    ASSERT_EQ(mask.width, 64);
    ASSERT_EQ(mask.height, 48);
    ASSERT_EQ(mask.channels, 1);
    int on = 0, mismatched = 0;
    for (int j = 0; j < mask.height; ++j) {
      for (int i = 0; i < mask.width; ++i) {
        const bool m = mask.at(i, j, 0) != 0.f;
        on += m;
        // The backdrop is behind the tooth: a tooth pixel is one whose ray hits the enamel.
        mismatched += m != RayHitsMesh(s.cameras[c], i + 0.5, j + 0.5, s.teeth[0].enamel_mesh);
      }
    }
    EXPECT_LE(mismatched, 1);  // only pixel centres exactly on a silhouette edge may differ
    // The tooth covers a good part of the frame (~25% for a 24 x 8.5 mm tooth).
    EXPECT_GT(on, 0.12 * 64 * 48);
    EXPECT_LT(on, 0.5 * 64 * 48);
  }
}

TEST(SyntheticCaptureTest, JawTeethPlacedWithoutOverlapAndWrappedByGums) {
  SyntheticCaptureOptions o;
  o.teeth = 14;
  o.lights = 2;
  const Scene s = Build(o);
  ASSERT_EQ(s.teeth.size(), 14u);
  std::set<std::string> names;
  for (const Tooth& t : s.teeth) names.insert(t.name);
  const std::set<std::string> fdi = {"11", "12", "13", "14", "15", "16", "17",
                                     "21", "22", "23", "24", "25", "26", "27"};
  EXPECT_EQ(names, fdi);
  std::string why;
  for (const Tooth& t : s.teeth) {
    SCOPED_TRACE(t.name);
    EXPECT_TRUE(IsClosedAndConsistentlyOriented(t.enamel_mesh, &why)) << why;
    EXPECT_GT(SignedVolume(t.enamel_mesh), 0.0);
    EXPECT_TRUE(IsNestedInside(t.dentin_mesh, t.enamel_mesh, &why)) << why;
    ASSERT_EQ(t.dentin_modes.size(), 3u);
    for (const TriangleMesh& m : t.dentin_modes) {
      EXPECT_EQ(m.num_vertices(), t.dentin_mesh.num_vertices());
    }
  }
  // No vertex of one tooth inside another's enamel, and neighbours keep their 0.2 mm.
  for (size_t a = 0; a < s.teeth.size(); ++a) {
    Eigen::Vector3d alo, ahi;
    Bounds(s.teeth[a].enamel_mesh, &alo, &ahi);
    for (size_t b = 0; b < s.teeth.size(); ++b) {
      if (a == b) continue;
      for (const Eigen::Vector3d& p : s.teeth[b].enamel_mesh.positions) {
        if ((p.array() < alo.array()).any() || (p.array() > ahi.array()).any()) continue;
        EXPECT_FALSE(IsInside(s.teeth[a].enamel_mesh, p))
            << s.teeth[b].name << " vertex inside " << s.teeth[a].name;
      }
      if (a < b) {
        EXPECT_GE(MeshSeparation(s.teeth[a].enamel_mesh, s.teeth[b].enamel_mesh, 1.0), 0.2)
            << s.teeth[a].name << "-" << s.teeth[b].name;
      }
    }
  }
  // Gums: one closed surface around every root.
  ASSERT_EQ(s.gums.size(), 1u);
  const TriangleMesh& gums = s.gums[0].mesh;
  EXPECT_TRUE(IsClosedAndConsistentlyOriented(gums, &why)) << why;
  EXPECT_GT(SignedVolume(gums), 0.0);
  for (const Tooth& t : s.teeth) {
    // Root vertices: above (world +y) the cervical line by 0.5 mm, i.e. far from the crown.
    ToothType type;
    ASSERT_TRUE(ToothTypeFromFdi(t.name, &type)) << t.name;
    double ymin = 1e300;
    for (const Eigen::Vector3d& p : t.enamel_mesh.positions) ymin = std::min(ymin, p.y());
    const double cervical = ymin + WheelerDimensions(type).crown_length;
    int checked = 0;
    for (int v = 0; v < t.enamel_mesh.num_vertices(); v += 7) {
      const Eigen::Vector3d& p = t.enamel_mesh.positions[v];
      if (p.y() < cervical + 0.5) continue;
      ++checked;
      EXPECT_TRUE(IsInside(gums, p)) << t.name << " root vertex " << v << " outside the gums";
    }
    EXPECT_GT(checked, 100);
    // ... while the crown sticks out: its tip (the lowest vertex; the last pole vertex on the
    // anterior teeth, a cusp beside the central fossa on the posterior ones) and its labial face.
    const auto lowest = std::min_element(
        t.enamel_mesh.positions.begin(), t.enamel_mesh.positions.end(),
        [](const Eigen::Vector3d& p, const Eigen::Vector3d& q) { return p.y() < q.y(); });
    EXPECT_FALSE(IsInside(gums, *lowest));
    EXPECT_FALSE(IsInside(gums, t.enamel_mesh.positions.back()));
    if (type == ToothType::kCentralIncisor || type == ToothType::kLateralIncisor ||
        type == ToothType::kCanine) {
      EXPECT_NEAR(t.enamel_mesh.positions.back().y(), ymin, 1e-9);
    }
    int crown_checked = 0;
    for (int v = 0; v < t.enamel_mesh.num_vertices(); v += 13) {
      const Eigen::Vector3d& p = t.enamel_mesh.positions[v];
      if (p.y() > cervical - 2.5) continue;
      ++crown_checked;
      EXPECT_FALSE(IsInside(gums, p)) << t.name << " crown vertex " << v << " inside the gums";
    }
    EXPECT_GT(crown_checked, 20);
  }
  // Arch proportions: ~50 mm between the first molars, ~45 mm deep.
  auto centre = [&](const std::string& name) {
    for (const Tooth& t : s.teeth) {
      if (t.name != name) continue;
      Eigen::Vector3d lo, hi;
      Bounds(t.enamel_mesh, &lo, &hi);
      return Eigen::Vector3d(0.5 * (lo + hi));
    }
    return Eigen::Vector3d(Eigen::Vector3d::Constant(NAN));
  };
  const double molar_width = (centre("26") - centre("16")).x();
  EXPECT_GT(molar_width, 45.0);
  EXPECT_LT(molar_width, 60.0);
  Eigen::Vector3d lo11, hi11, lo27, hi27;
  Bounds(s.teeth[0].enamel_mesh, &lo11, &hi11);
  Bounds(s.teeth.back().enamel_mesh, &lo27, &hi27);
  EXPECT_GT(hi11.z() - lo27.z(), 38.0);
  EXPECT_LT(hi11.z() - lo27.z(), 52.0);
  // The cavity slab is closed and behind everything.
  ASSERT_EQ(s.diffuse.size(), 1u);
  EXPECT_EQ(s.diffuse[0].name, "cavity");
  EXPECT_TRUE(IsClosedAndConsistentlyOriented(s.diffuse[0].mesh, &why)) << why;
  Eigen::Vector3d glo, ghi, clo, chi;
  Bounds(gums, &glo, &ghi);
  Bounds(s.diffuse[0].mesh, &clo, &chi);
  EXPECT_LT(chi.z(), glo.z());
  ExpectRgbEq(s.diffuse[0].albedo, LiteratureCavityAlbedo());
}

TEST(SyntheticCaptureTest, JawCamerasSeeEveryToothAndGumsHideRoots) {
  SyntheticCaptureOptions o;
  o.teeth = 14;
  o.lights = 1;
  const Scene s = Build(o);
  for (const Tooth& t : s.teeth) {
    double best = 0;
    for (const Camera& cam : s.cameras) best = std::max(best, FractionInFrame(cam, t.enamel_mesh));
    EXPECT_GT(best, 0.9) << t.name;
  }
  for (int c = 0; c < 3; ++c) {
    const Image visible = RasteriseMask(s, c, true), all = RasteriseMask(s, c, false);
    int nv = 0, na = 0;
    for (size_t k = 0; k < visible.pixels.size(); ++k) {
      EXPECT_LE(visible.pixels[k], all.pixels[k]);  // occlusion only removes pixels
      nv += visible.pixels[k] != 0;
      na += all.pixels[k] != 0;
    }
    EXPECT_GT(nv, 0.1 * visible.pixels.size());
    EXPECT_LT(nv, na);  // roots inside the gums are hidden
  }
}

TEST(SyntheticCaptureTest, WrittenCaptureLoadsAndValidates) {
  SyntheticCaptureOptions o;
  o.lights = 4;
  Scene capture, truth;
  std::string error;
  ASSERT_TRUE(BuildSyntheticCapture(o, &capture, &truth, &error)) << error;
  TempDir dir("ivory-synth");
  ASSERT_TRUE(WriteSyntheticCapture(dir.path(), capture, truth, &error)) << error;
  SceneLoadOptions lo;
  lo.load_photos = false;
  Scene loaded, loaded_truth;
  ASSERT_TRUE(LoadScene(dir / "scene.json", lo, &loaded, &error)) << error;
  ASSERT_TRUE(LoadScene(dir / "truth.json", lo, &loaded_truth, &error)) << error;
  ASSERT_EQ(loaded.teeth.size(), 1u);
  EXPECT_EQ(loaded.teeth[0].enamel_mesh.num_vertices(),
            capture.teeth[0].enamel_mesh.num_vertices());
  EXPECT_EQ(loaded.teeth[0].dentin_modes.size(), 3u);
  EXPECT_EQ(loaded.images.size(), 12u);
  EXPECT_EQ(loaded.teeth[0].dentin_weights, Eigen::Vector3d::Zero());
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(loaded_truth.teeth[0].dentin_weights[k], truth.teeth[0].dentin_weights[k], 1e-12);
    EXPECT_NEAR(loaded_truth.teeth[0].enamel.sigma_t[k], truth.teeth[0].enamel.sigma_t[k],
                1e-12 * truth.teeth[0].enamel.sigma_t[k]);
  }
  EXPECT_NEAR((loaded.cameras[1].world_to_camera - capture.cameras[1].world_to_camera).norm(), 0,
              1e-9);
  // Mesh files round-trip the geometry (the loader may reorder vertices; volume is invariant).
  EXPECT_NEAR(SignedVolume(loaded.teeth[0].dentin_modes[1]),
              SignedVolume(capture.teeth[0].dentin_modes[1]), 1e-6);
  // Masks on disk are the rasterised masks.
  for (int c = 0; c < 3; ++c) {
    Image m;
    ASSERT_TRUE(ReadImage(dir / ("masks/" + capture.cameras[c].name + ".png"), &m, &error))
        << error;
    const Image expect = RasteriseMask(truth, c);
    ASSERT_EQ(m.width, expect.width);
    ASSERT_EQ(m.height, expect.height);
    for (int j = 0; j < m.height; ++j) {
      for (int i = 0; i < m.width; ++i) EXPECT_EQ(m.at(i, j, 0), expect.at(i, j, 0));
    }
  }
  EXPECT_TRUE(std::filesystem::is_directory(dir / "photos"));
}

TEST(SyntheticCaptureTest, WrittenJawLoadsAndValidates) {
  SyntheticCaptureOptions o;
  o.teeth = 14;
  o.lights = 2;
  o.cameras = 1;
  o.tooth_rings = 24;  // coarser, to keep the loader's nesting checks quick
  o.tooth_segments = 24;
  Scene capture, truth;
  std::string error;
  ASSERT_TRUE(BuildSyntheticCapture(o, &capture, &truth, &error)) << error;
  TempDir dir("ivory-synth-jaw");
  ASSERT_TRUE(WriteSyntheticCapture(dir.path(), capture, truth, &error)) << error;
  SceneLoadOptions lo;
  lo.load_photos = false;
  Scene loaded;
  ASSERT_TRUE(LoadScene(dir / "truth.json", lo, &loaded, &error)) << error;
  EXPECT_EQ(loaded.teeth.size(), 14u);
  EXPECT_EQ(loaded.gums.size(), 1u);
  EXPECT_EQ(loaded.diffuse.size(), 1u);
  EXPECT_EQ(loaded.images.size(), 2u);
}

TEST(SyntheticCaptureTest, RejectsBadOptions) {
  Scene a, b;
  std::string error;
  SyntheticCaptureOptions o;
  o.teeth = 2;
  EXPECT_FALSE(BuildSyntheticCapture(o, &a, &b, &error));
  EXPECT_NE(error.find("teeth"), std::string::npos);
  o = SyntheticCaptureOptions();
  o.cameras = 4;
  EXPECT_FALSE(BuildSyntheticCapture(o, &a, &b, &error));
  EXPECT_NE(error.find("cameras"), std::string::npos);
  o = SyntheticCaptureOptions();
  o.width = 0;
  EXPECT_FALSE(BuildSyntheticCapture(o, &a, &b, &error));
  EXPECT_NE(error.find("width"), std::string::npos);
  o = SyntheticCaptureOptions();
  o.spp = 0;
  EXPECT_FALSE(BuildSyntheticCapture(o, &a, &b, &error));
  EXPECT_NE(error.find("spp"), std::string::npos);
}

TEST(SyntheticCaptureTest, SensorNoiseHasPoissonGaussianStatistics) {
  const int w = 100, h = 100;
  const double value = 0.3, gain = 1000.0, read = 0.01;
  Image img(w, h, 3);
  for (float& v : img.pixels) v = value;
  Image copy = img;
  AddSensorNoise(&img, gain, read, 5);
  AddSensorNoise(&copy, gain, read, 5);
  EXPECT_EQ(img.pixels, copy.pixels);  // deterministic
  const double n = img.pixels.size();
  double sum = 0, sum2 = 0;
  for (float v : img.pixels) {
    sum += v;
    sum2 += double(v) * v;
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  const double expected_var = value / gain + read * read;
  EXPECT_NEAR(mean, value, 5 * std::sqrt(expected_var / n));
  // The variance's standard error for a nearly Gaussian sample is var sqrt(2 / n).
  EXPECT_NEAR(var, expected_var, 5 * expected_var * std::sqrt(2.0 / n));
  // No gain, no read noise: unchanged.
  Image same(4, 4, 3);
  for (float& v : same.pixels) v = 0.25f;
  AddSensorNoise(&same, 0.0, 0.0, 1);
  for (float v : same.pixels) EXPECT_EQ(v, 0.25f);
}

TEST(SyntheticCaptureTest, StartOffsetMovesTheStartNotTheTruth) {
  SyntheticCaptureOptions o;
  o.lights = 2;
  Scene truth0, truth1;
  const Scene start0 = Build(o, &truth0);
  o.start_offset = 0.5;
  const Scene start1 = Build(o, &truth1);
  const Tooth &a = start0.teeth[0], &b = start1.teeth[0];
  for (int c = 0; c < 3; ++c) {
    EXPECT_DOUBLE_EQ(b.enamel.sigma_t[c], 1.5 * a.enamel.sigma_t[c]);
    EXPECT_DOUBLE_EQ(b.dentin.sigma_t[c], 1.5 * a.dentin.sigma_t[c]);
    EXPECT_NEAR(1 - b.enamel.albedo[c], 1.5 * (1 - a.enamel.albedo[c]), 1e-15);
    EXPECT_NEAR(1 - b.dentin.albedo[c], 1.5 * (1 - a.dentin.albedo[c]), 1e-15);
    EXPECT_EQ(truth1.teeth[0].enamel.sigma_t[c], truth0.teeth[0].enamel.sigma_t[c]);
    EXPECT_EQ(truth1.teeth[0].dentin.albedo[c], truth0.teeth[0].dentin.albedo[c]);
  }
  EXPECT_TRUE((b.enamel.phase.g1 == a.enamel.phase.g1).all());  // the phase is not moved
  Scene x, y;
  std::string error;
  for (double bad : {-1.0, 1.5, std::nan("")}) {
    o.start_offset = bad;
    EXPECT_FALSE(BuildSyntheticCapture(o, &x, &y, &error)) << bad;
    EXPECT_NE(error.find("start_offset"), std::string::npos) << error;
  }
}

}  // namespace
}  // namespace ivory
