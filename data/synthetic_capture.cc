#include "data/synthetic_capture.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "data/capture_rig.h"
#include "data/file_util.h"
#include "data/jaw_layout.h"
#include "data/tooth_geometry.h"
#include "model/literature.h"

namespace ivory {
namespace {

uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Streams and parameter ids of the truth perturbation (synthetic_capture.h).
constexpr uint64_t kGumsStream = 1000, kCavityStream = 2000, kAbsorptionStream = 3000,
                   kWeightsStream = 4000;
enum Param : uint64_t { kSigmaT, kAlbedo, kBeta, kG1, kG2, kAbsorption, kWeight };

Rgb PerturbAbsorption(uint64_t seed, uint64_t stream) {
  Rgb a;
  for (int c = 0; c < 3; ++c)
    a[c] = 1.0 - 0.04 * (1.0 + PerturbationUniform(seed, stream, kAbsorption, c));
  return a;
}

std::string MeshFile(const std::string& stem) { return "meshes/" + stem + ".obj"; }

// A tooth entry with its meshes; parameters are filled by the caller.
Tooth MakeToothEntry(const std::string& name, const ToothShape& shape) {
  Tooth t;
  t.name = name;
  t.enamel_mesh_file = MeshFile(name + "_enamel");
  t.dentin_mesh_file = MeshFile(name + "_dentin");
  for (int k = 0; k < 3; ++k) {
    t.dentin_mode_files.push_back(MeshFile(name + "_dentin_" + DentinModeName(k)));
  }
  t.enamel_mesh = shape.enamel;
  t.dentin_mesh = shape.dentin;
  t.dentin_modes.assign(shape.modes.begin(), shape.modes.end());
  t.surface.eta = kEnamelEta;
  t.surface.absorption = Rgb::Ones();
  t.enamel = LiteratureEnamel();
  t.dentin = LiteratureDentin();
  return t;
}

struct Raster {
  int width = 0, height = 0;
  std::vector<double> inv_depth;  // 1/z of the nearest surface, 0 where none
  std::vector<char> tooth;        // whether that surface is enamel
};

// Pixel-centre rasterisation of `mesh` into the depth buffer. Triangles with a corner at or
// behind the camera plane are skipped (nothing of a capture is near a camera).
void RasteriseMesh(const Camera& camera, const TriangleMesh& mesh, bool is_tooth, Raster* r) {
  std::vector<Eigen::Vector3d> q(mesh.positions.size());
  std::vector<Eigen::Vector2d> p(mesh.positions.size());
  for (size_t v = 0; v < q.size(); ++v) {
    q[v] = ToCamera(camera, mesh.positions[v]);
    if (q[v].z() > 1e-6) p[v] = ProjectToPixel(camera, q[v]);
  }
  for (const Eigen::Vector3i& t : mesh.triangles) {
    if (q[t[0]].z() <= 1e-6 || q[t[1]].z() <= 1e-6 || q[t[2]].z() <= 1e-6) continue;
    const Eigen::Vector2d &a = p[t[0]], &b = p[t[1]], &c = p[t[2]];
    const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (area == 0.0) continue;
    const double xmin = std::min({a.x(), b.x(), c.x()}), xmax = std::max({a.x(), b.x(), c.x()});
    const double ymin = std::min({a.y(), b.y(), c.y()}), ymax = std::max({a.y(), b.y(), c.y()});
    // Pixel centres i + 0.5 within [xmin, xmax].
    const int i0 = std::max(0, static_cast<int>(std::ceil(xmin - 0.5)));
    const int i1 = std::min(r->width - 1, static_cast<int>(std::floor(xmax - 0.5)));
    const int j0 = std::max(0, static_cast<int>(std::ceil(ymin - 0.5)));
    const int j1 = std::min(r->height - 1, static_cast<int>(std::floor(ymax - 0.5)));
    const double iz[3] = {1.0 / q[t[0]].z(), 1.0 / q[t[1]].z(), 1.0 / q[t[2]].z()};
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const Eigen::Vector2d s(i + 0.5, j + 0.5);
        auto edge = [&](const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
          return (v - u).x() * (s - u).y() - (v - u).y() * (s - u).x();
        };
        // Barycentrics (screen space); the centre is covered when all are >= 0.
        const double w0 = edge(b, c) / area, w1 = edge(c, a) / area, w2 = edge(a, b) / area;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const double inv = w0 * iz[0] + w1 * iz[1] + w2 * iz[2];  // 1/z is affine on screen
        const size_t k = size_t(j) * r->width + i;
        if (inv > r->inv_depth[k]) {
          r->inv_depth[k] = inv;
          r->tooth[k] = is_tooth;
        }
      }
    }
  }
}

bool SameFiles(const Scene& a, const Scene& b, std::string* error) {
  auto fail = [&](const std::string& what) {
    *error = "capture and truth differ in " + what;
    return false;
  };
  if (a.teeth.size() != b.teeth.size()) return fail("the number of teeth");
  for (size_t i = 0; i < a.teeth.size(); ++i) {
    const Tooth &x = a.teeth[i], &y = b.teeth[i];
    if (x.name != y.name || x.enamel_mesh_file != y.enamel_mesh_file ||
        x.dentin_mesh_file != y.dentin_mesh_file || x.dentin_mode_files != y.dentin_mode_files) {
      return fail("teeth[" + std::to_string(i) + "] (name or mesh files)");
    }
  }
  if (a.gums.size() != b.gums.size() || a.diffuse.size() != b.diffuse.size()) {
    return fail("gums or diffuse objects");
  }
  for (size_t i = 0; i < a.gums.size(); ++i) {
    if (a.gums[i].mesh_file != b.gums[i].mesh_file) return fail("gums mesh files");
  }
  for (size_t i = 0; i < a.diffuse.size(); ++i) {
    if (a.diffuse[i].mesh_file != b.diffuse[i].mesh_file) return fail("diffuse mesh files");
  }
  if (a.images.size() != b.images.size() || a.cameras.size() != b.cameras.size()) {
    return fail("images or cameras");
  }
  for (size_t i = 0; i < a.images.size(); ++i) {
    if (a.images[i].file != b.images[i].file || a.images[i].mask_file != b.images[i].mask_file) {
      return fail("images[" + std::to_string(i) + "] files");
    }
  }
  return true;
}

}  // namespace

uint64_t PhotoRenderSeed(uint64_t seed, size_t image) {
  const uint64_t s = seed * 0x9E3779B97F4A7C15ULL + 2 * image + 1;
  return s == 0 ? 1 : s;
}

double PerturbationUniform(uint64_t seed, uint64_t stream, uint64_t parameter, int channel) {
  uint64_t h = SplitMix64(seed);
  h = SplitMix64(h ^ stream);
  h = SplitMix64(h ^ parameter);
  h = SplitMix64(h ^ static_cast<uint64_t>(channel));
  // 53 random bits -> [0, 1) -> [-1, 1).
  return 2.0 * (static_cast<double>(h >> 11) * 0x1.0p-53) - 1.0;
}

Medium PerturbMedium(const Medium& m, uint64_t seed, uint64_t stream) {
  Medium out = m;
  for (int c = 0; c < 3; ++c) {
    auto u = [&](Param p) { return PerturbationUniform(seed, stream, p, c); };
    out.sigma_t[c] = m.sigma_t[c] * std::exp(0.2 * u(kSigmaT));
    // In kappa = -log10(1 - albedo) (ARCHITECTURE.md §5 transform), so albedo stays in (0, 1).
    const double a = std::clamp(m.albedo[c], 0.0, 1.0 - 1e-12);
    const double kappa = -std::log10(1.0 - a) * std::exp(0.2 * u(kAlbedo));
    out.albedo[c] = 1.0 - std::pow(10.0, -kappa);
    out.phase.beta[c] = std::clamp(m.phase.beta[c] + 0.05 * u(kBeta), 0.0, 1.0);
    out.phase.g1[c] = std::clamp(m.phase.g1[c] + 0.05 * u(kG1), -0.95, 0.95);
    out.phase.g2[c] = std::clamp(m.phase.g2[c] + 0.05 * u(kG2), -0.95, 0.95);
  }
  return out;
}

bool BuildSyntheticCapture(const SyntheticCaptureOptions& options, Scene* capture, Scene* truth,
                           std::string* error) {
  if (options.teeth != 1 && options.teeth != 14) {
    *error = "teeth: " + std::to_string(options.teeth) +
             " is not supported (1: a central incisor, 14: the upper jaw)";
    return false;
  }
  if (options.spp < 1 || options.max_depth < 1) {
    *error = "spp and max_depth must be at least 1 (spp " + std::to_string(options.spp) +
             ", max_depth " + std::to_string(options.max_depth) + ")";
    return false;
  }
  if (options.tooth_rings < 4 || options.tooth_segments < 8 || options.tooth_segments % 2 != 0) {
    *error = "tooth_rings must be >= 4 and tooth_segments even and >= 8 (" +
             std::to_string(options.tooth_rings) + ", " + std::to_string(options.tooth_segments) +
             ")";
    return false;
  }
  if (!(options.start_offset > -1.0 && options.start_offset <= 1.0)) {
    *error = "start_offset: " + std::to_string(options.start_offset) + " is not in (-1, 1]";
    return false;
  }
  Scene s;
  s.render.max_depth = options.max_depth;
  s.render.spp = options.spp;
  s.render.seed = options.seed;

  std::vector<Eigen::Vector3d> fit;  // points the cameras frame
  ToothShapeOptions tooth_options;
  tooth_options.rings = options.tooth_rings;
  tooth_options.segments = options.tooth_segments;
  if (options.teeth == 1) {
    const ToothShape shape = MakeTooth(ToothType::kCentralIncisor, tooth_options);
    s.teeth.push_back(MakeToothEntry("11", shape));
    fit = shape.enamel.positions;  // without gums the root is in view
  }
  if (options.teeth == 1 && options.backdrop) {
    DiffuseObject backdrop;
    backdrop.name = "backdrop";
    backdrop.mesh_file = MeshFile("backdrop");
    backdrop.albedo = Rgb::Constant(0.5);
    backdrop.mesh = MakeBox({-60.0, -60.0, -25.0}, {60.0, 60.0, -22.0});
    s.diffuse.push_back(backdrop);
  }
  if (options.teeth != 1) {
    JawOptions jaw_options;
    jaw_options.tooth = tooth_options;
    const JawLayout jaw = MakeUpperJaw(jaw_options);
    for (const PlacedTooth& t : jaw.teeth) {
      s.teeth.push_back(MakeToothEntry(t.name, t.shape));
      // Frame the crowns: the roots are hidden in the gums.
      for (int v = 0; v < t.shape.enamel.num_vertices(); ++v) {
        if (t.shape.enamel_axial[v] >= 0.0) fit.push_back(t.shape.enamel.positions[v]);
      }
    }
    Gums gums;
    gums.name = "upper";
    gums.mesh_file = MeshFile("gums");
    gums.medium = LiteratureGums();
    gums.surface.eta = kGumsEta;
    gums.surface.absorption = Rgb::Ones();
    gums.mesh = jaw.gums;
    s.gums.push_back(gums);
    DiffuseObject cavity;
    cavity.name = "cavity";
    cavity.mesh_file = MeshFile("cavity");
    cavity.albedo = LiteratureCavityAlbedo();
    cavity.mesh = jaw.cavity;
    s.diffuse.push_back(cavity);
  }

  // Rig: aimed at the centre of the framed points' bounds.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const Eigen::Vector3d& p : fit) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d target = 0.5 * (lo + hi);
  RigOptions rig;
  rig.cameras = options.cameras;
  rig.width = options.width;
  rig.height = options.height;
  rig.camera_distance = options.camera_distance;
  rig.side_angle_deg = options.camera_side_angle_deg;
  rig.lights = options.lights;
  rig.full_sphere = options.full_sphere_lights;
  rig.light_distance = options.light_distance;
  rig.light_intensity = options.light_intensity;
  if (!MakeCameras(rig, target, fit, &s.cameras, error) ||
      !MakeLights(rig, target, &s.lights, error)) {
    return false;
  }
  for (size_t c = 0; c < s.cameras.size(); ++c) {
    for (size_t l = 0; l < s.lights.size(); ++l) {
      Photo photo;
      photo.camera = s.cameras[c].name;
      photo.light = s.lights[l].name;
      photo.file = "photos/" + photo.camera + "_" + photo.light + ".exr";
      photo.mask_file = "masks/" + photo.camera + ".png";
      photo.camera_index = static_cast<int>(c);
      photo.light_index = static_cast<int>(l);
      s.images.push_back(photo);
    }
  }

  // Truth: the same capture with perturbed parameters.
  Scene t = s;
  const uint64_t seed = options.seed;
  for (size_t i = 0; i < t.teeth.size(); ++i) {
    Tooth& tooth = t.teeth[i];
    tooth.enamel = PerturbMedium(tooth.enamel, seed, 2 * i);
    tooth.dentin = PerturbMedium(tooth.dentin, seed, 2 * i + 1);
    tooth.surface.absorption = PerturbAbsorption(seed, kAbsorptionStream + i);
    const Eigen::Vector3d base(0.3, -0.2, 0.4);
    for (int k = 0; k < 3; ++k) {
      tooth.dentin_weights[k] =
          base[k] + 0.1 * PerturbationUniform(seed, kWeightsStream + i, kWeight, k);
    }
  }
  for (Gums& g : t.gums) {
    g.medium = PerturbMedium(g.medium, seed, kGumsStream);
    g.surface.absorption = PerturbAbsorption(seed, kGumsStream);
  }
  for (DiffuseObject& d : t.diffuse) {
    if (d.name != "cavity") continue;  // the backdrop is a known grey card
    for (int c = 0; c < 3; ++c) {
      d.albedo[c] = std::clamp(
          d.albedo[c] * (1.0 + 0.15 * PerturbationUniform(seed, kCavityStream, kAlbedo, c)), 0.01,
          1.0);
    }
  }
  // A start further from the truth than the literature, when asked: the truth is built above
  // from the literature values and does not depend on it.
  if (options.start_offset != 0.0) {
    const double f = 1.0 + options.start_offset;
    for (Tooth& tooth : s.teeth) {
      for (Medium* m : {&tooth.enamel, &tooth.dentin}) {
        m->sigma_t *= f;
        m->albedo = 1.0 - (1.0 - m->albedo) * f;
      }
    }
  }
  *capture = std::move(s);
  *truth = std::move(t);
  return true;
}

bool WriteSyntheticCapture(const std::string& dir, const Scene& capture, const Scene& truth,
                           std::string* error) {
  if (!SameFiles(capture, truth, error)) return false;
  for (const char* sub : {"", "/meshes", "/masks", "/photos"}) {
    if (!MakeDirectories(dir + sub, error)) return false;
  }
  auto write = [&](const std::string& file, const TriangleMesh& mesh) {
    return WriteObj(ResolvePath(dir, file), mesh, error);
  };
  for (const Tooth& t : capture.teeth) {
    if (!write(t.enamel_mesh_file, t.enamel_mesh) || !write(t.dentin_mesh_file, t.dentin_mesh)) {
      return false;
    }
    if (t.dentin_modes.size() != t.dentin_mode_files.size()) {
      *error = "tooth " + t.name + ": " + std::to_string(t.dentin_mode_files.size()) +
               " mode files but " + std::to_string(t.dentin_modes.size()) + " mode meshes";
      return false;
    }
    for (size_t k = 0; k < t.dentin_modes.size(); ++k) {
      if (!write(t.dentin_mode_files[k], t.dentin_modes[k])) return false;
    }
  }
  for (const Gums& g : capture.gums) {
    if (!write(g.mesh_file, g.mesh)) return false;
  }
  for (const DiffuseObject& d : capture.diffuse) {
    if (!write(d.mesh_file, d.mesh)) return false;
  }
  // One mask per camera (every photo of a camera shares it).
  for (size_t c = 0; c < truth.cameras.size(); ++c) {
    std::string file;
    for (const Photo& p : truth.images) {
      if (p.camera == truth.cameras[c].name && !p.mask_file.empty()) file = p.mask_file;
    }
    if (file.empty()) continue;
    if (!WriteMaskPng(ResolvePath(dir, file), RasteriseMask(truth, static_cast<int>(c)), error)) {
      return false;
    }
  }
  return WriteScene(ResolvePath(dir, "scene.json"), capture, error) &&
         WriteScene(ResolvePath(dir, "truth.json"), truth, error);
}

Image RasteriseMask(const Scene& scene, int camera_index, bool occlusion) {
  const Camera& camera = scene.cameras.at(camera_index);
  Raster r;
  r.width = camera.width;
  r.height = camera.height;
  r.inv_depth.assign(size_t(r.width) * r.height, 0.0);
  r.tooth.assign(r.inv_depth.size(), 0);
  for (const Tooth& t : scene.teeth) RasteriseMesh(camera, t.enamel_mesh, true, &r);
  if (occlusion) {
    for (const Gums& g : scene.gums) RasteriseMesh(camera, g.mesh, false, &r);
    for (const DiffuseObject& d : scene.diffuse) RasteriseMesh(camera, d.mesh, false, &r);
  }
  Image mask(r.width, r.height, 1);
  for (size_t k = 0; k < r.tooth.size(); ++k) mask.pixels[k] = r.tooth[k] ? 1.f : 0.f;
  return mask;
}

void AddSensorNoise(Image* image, double gain, double read, uint64_t seed) {
  std::mt19937_64 rng(SplitMix64(seed));
  std::normal_distribution<double> normal(0.0, 1.0);
  for (float& v : image->pixels) {
    double x = 0.0;
    if (gain > 0) {
      const double mean = std::max(0.0, static_cast<double>(v)) * gain;
      x = mean > 0 ? static_cast<double>(std::poisson_distribution<long long>(mean)(rng)) / gain
                   : 0.0;
    } else {
      x = v;
    }
    if (read > 0) x += read * normal(rng);
    v = static_cast<float>(x);
  }
}

}  // namespace ivory
