#include "solver/grid_search_init.h"

#include <glog/logging.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>

#include "render/renderer.h"
#include "render/volume_path_tracer.h"
#include "solver/distributed.h"

namespace ivory {
namespace {

// GridSearchPhase: beta, and g1 - g2 = split / beta.
constexpr double kGridBeta = 0.9;
constexpr double kGridLobeSplit = 0.1;
constexpr double kMinGridG = -0.85, kMaxGridG = 0.95;
// Largest relative standard error of Σ C_a C_b for which the unbiased ratio is used (see the
// selection below).
constexpr double kMaxRelativeError = 0.1;

double Kappa(double albedo) { return -std::log10(1.0 - albedo); }

// The per-photo data of the error: valid pixels and their reference values.
struct PhotoTarget {
  int camera = -1, light = -1;
  std::vector<int> pixels;  // row-major indices of the valid pixels
  std::vector<Rgb> ref;     // reference value of each valid pixel
};

// Σ over valid pixels of one photo, per channel, for two independent renders a and b (halves
// of the samples): a_k = Σ bin^a_k ref, b_k = Σ bin^b_k ref, d_m = Σ_{k+l=m} bin^a_k bin^b_l.
// daa_m, dbb_m: the same with bin^a bin^a and bin^b bin^b (for the halves' agreement).
struct Moments {
  std::vector<Rgb> a, b, d, daa, dbb;
  explicit Moments(int max_order = 0)
      : a(max_order + 1, Rgb::Zero()),
        b(max_order + 1, Rgb::Zero()),
        d(2 * max_order + 1, Rgb::Zero()),
        daa(d),
        dbb(d) {}
  // As doubles (for the exchange between processes): a, b, d, daa, dbb, RGB each.
  std::vector<double> Flatten() const {
    std::vector<double> out;
    for (const std::vector<Rgb>* v : {&a, &b, &d, &daa, &dbb}) {
      for (const Rgb& c : *v) out.insert(out.end(), {c[0], c[1], c[2]});
    }
    return out;
  }
  static Moments Unflatten(const std::vector<double>& in, int max_order) {
    Moments m(max_order);
    size_t at = 0;
    for (std::vector<Rgb>* v : {&m.a, &m.b, &m.d, &m.daa, &m.dbb}) {
      for (Rgb& c : *v) {
        c = Rgb(in[at], in[at + 1], in[at + 2]);
        at += 3;
      }
    }
    CHECK_EQ(at, in.size()) << "grid search: malformed moments";
    return m;
  }
  void Add(const Moments& o) {
    for (size_t k = 0; k < a.size(); ++k) a[k] += o.a[k], b[k] += o.b[k];
    for (size_t m = 0; m < d.size(); ++m) {
      d[m] += o.d[m];
      daa[m] += o.daa[m];
      dbb[m] += o.dbb[m];
    }
  }
};

// The two halves a and b of a pixel's samples are independent estimates of the same binned
// expectation C̄. The error needs (Σ C̄ ref)² and Σ C̄²: (Σ C_a ref)(Σ C_b ref) and Σ C_a C_b
// estimate them without bias. The plain (Σ C ref)² / Σ C² is biased by the renders' variance,
// which grows with albedo, density and anisotropy: it steers the search to dark, smooth
// candidates. Cross products of both sums also keep a rare bright path (in one half only) in
// the numerator and the denominator alike, so the ratio stays stable.
Moments PhotoMoments(const std::vector<std::vector<Rgb>>& bins_a,
                     const std::vector<std::vector<Rgb>>& bins_b, const PhotoTarget& target,
                     int max_order) {
  Moments mom(max_order);
  auto last_nonzero = [&](const std::vector<Rgb>& b) {
    int last = max_order;
    while (last >= 0 && (b[last] == 0).all()) --last;
    return last;
  };
  for (size_t i = 0; i < target.pixels.size(); ++i) {
    const std::vector<Rgb>& a = bins_a[target.pixels[i]];
    const std::vector<Rgb>& b = bins_b[target.pixels[i]];
    // Paths rarely reach the last orders: the sums stop at the last nonzero bin.
    const int last_a = last_nonzero(a), last_b = last_nonzero(b);
    for (int k = 0; k <= last_a; ++k) mom.a[k] += a[k] * target.ref[i];
    for (int k = 0; k <= last_b; ++k) mom.b[k] += b[k] * target.ref[i];
    for (int k = 0; k <= last_a; ++k) {
      for (int l = 0; l <= last_b; ++l) mom.d[k + l] += a[k] * b[l];
    }
    for (int k = 0; k <= last_a; ++k) {
      mom.daa[2 * k] += a[k] * a[k];
      for (int l = k + 1; l <= last_a; ++l) mom.daa[k + l] += 2.0 * a[k] * a[l];
    }
    for (int k = 0; k <= last_b; ++k) {
      mom.dbb[2 * k] += b[k] * b[k];
      for (int l = k + 1; l <= last_b; ++l) mom.dbb[k + l] += 2.0 * b[k] * b[l];
    }
  }
  return mom;
}

// Σ_k x^k coefficients[k] by Horner's rule, per channel.
Rgb Polynomial(const std::vector<Rgb>& coefficients, double x) {
  Rgb sum = Rgb::Zero();
  for (size_t k = coefficients.size(); k-- > 0;) sum = sum * x + coefficients[k];
  return sum;
}

bool CheckOptions(const GridSearchOptions& o, std::string* error) {
  auto fail = [&](const std::string& what) {
    *error = "grid search: " + what;
    return false;
  };
  if (o.total_points < 1)
    return fail("total_points must be >= 1, got " + std::to_string(o.total_points));
  if (o.densities < 0 || o.anisotropies < 0) {
    return fail("densities and anisotropies must be >= 0 (0: automatic), got " +
                std::to_string(o.densities) + ", " + std::to_string(o.anisotropies));
  }
  if (!(o.sigma_min > 0) || !(o.sigma_max >= o.sigma_min) || !std::isfinite(o.sigma_max)) {
    return fail("need 0 < sigma_min <= sigma_max, got " + std::to_string(o.sigma_min) + ", " +
                std::to_string(o.sigma_max));
  }
  if (!(o.g_min >= kMinGridG) || !(o.g_max <= kMaxGridG) || !(o.g_min <= o.g_max)) {
    return fail("need -0.85 <= g_min <= g_max <= 0.95, got " + std::to_string(o.g_min) + ", " +
                std::to_string(o.g_max));
  }
  if (!(o.albedo_min > 0) || !(o.albedo_max < 1) || !(o.albedo_min <= o.albedo_max)) {
    return fail("need 0 < albedo_min <= albedo_max < 1, got " + std::to_string(o.albedo_min) +
                ", " + std::to_string(o.albedo_max));
  }
  if (o.spp < 2 || o.spp % 2 != 0) {
    return fail("spp must be even and >= 2 (two independent halves), got " + std::to_string(o.spp));
  }
  if (o.max_depth < 0) return fail("max_depth must be >= 0, got " + std::to_string(o.max_depth));
  return true;
}

}  // namespace

void GridSearchShape(const GridSearchOptions& options, int* densities, int* anisotropies,
                     int* albedos) {
  const double root = std::cbrt(static_cast<double>(std::max(1, options.total_points)));
  *densities = options.densities > 0 ? options.densities
                                     : std::max(2, static_cast<int>(std::lround(0.4 * root)));
  *anisotropies = options.anisotropies > 0 ? options.anisotropies
                                           : std::max(2, static_cast<int>(std::lround(0.2 * root)));
  *albedos = std::max(2, options.total_points / (*densities * *anisotropies));
}

std::vector<double> GridSearchDensities(int count, double sigma_min, double sigma_max) {
  std::vector<double> v(count);
  for (int i = 0; i < count; ++i) {
    const double t = count > 1 ? double(i) / (count - 1) : 0.5;
    v[i] = sigma_min * std::pow(sigma_max / sigma_min, t);
  }
  return v;
}

std::vector<double> GridSearchAnisotropies(int count, double g_min, double g_max) {
  std::vector<double> v(count);
  for (int i = 0; i < count; ++i) {
    const double t = count > 1 ? double(i) / (count - 1) : 0.5;
    v[i] = g_min + (g_max - g_min) * t;
  }
  return v;
}

std::vector<double> GridSearchAlbedos(int count, double albedo_min, double albedo_max) {
  const double k0 = Kappa(albedo_min), k1 = Kappa(albedo_max);
  std::vector<double> v(count);
  for (int i = 0; i < count; ++i) {
    const double t = count > 1 ? double(i) / (count - 1) : 0.5;
    v[i] = 1.0 - std::pow(10.0, -(k0 + (k1 - k0) * t));
  }
  return v;
}

TwoLobePhase GridSearchPhase(const Rgb& g) {
  TwoLobePhase p;
  p.beta = Rgb::Constant(kGridBeta);
  p.g2 = g - kGridLobeSplit;
  p.g1 = g + kGridLobeSplit * (1 - kGridBeta) / kGridBeta;
  return p;
}

bool GridSearchInitialization(const Scene& scene, const GridSearchOptions& options,
                              GridSearchResult* result, std::string* error) {
  const auto start = std::chrono::steady_clock::now();
  if (!CheckOptions(options, error)) return false;
  if (scene.teeth.empty()) {
    *error = "grid search: the scene has no teeth";
    return false;
  }

  // ---- The photos: loaded ones, checked, then an evenly spread subset.
  std::vector<int> loaded;
  for (size_t i = 0; i < scene.images.size(); ++i) {
    const Photo& photo = scene.images[i];
    if (photo.image.width == 0) continue;
    const std::string name = "grid search: images[" + std::to_string(i) + "] (" + photo.file + ")";
    if (photo.camera_index < 0 || photo.camera_index >= int(scene.cameras.size()) ||
        photo.light_index < 0 || photo.light_index >= int(scene.lights.size())) {
      *error = name + ": camera or light not resolved";
      return false;
    }
    const Camera& cam = scene.cameras[photo.camera_index];
    if (photo.image.width != cam.width || photo.image.height != cam.height ||
        photo.image.channels < 3) {
      *error = name + ": image is " + std::to_string(photo.image.width) + "x" +
               std::to_string(photo.image.height) + "x" + std::to_string(photo.image.channels) +
               ", camera '" + cam.name + "' is " + std::to_string(cam.width) + "x" +
               std::to_string(cam.height) + " (RGB needed)";
      return false;
    }
    if (photo.mask.width != 0 &&
        (photo.mask.width != cam.width || photo.mask.height != cam.height)) {
      *error = name + ": mask is " + std::to_string(photo.mask.width) + "x" +
               std::to_string(photo.mask.height) + ", camera is " + std::to_string(cam.width) +
               "x" + std::to_string(cam.height);
      return false;
    }
    loaded.push_back(static_cast<int>(i));
  }
  if (loaded.empty()) {
    *error = "grid search: no photo is loaded";
    return false;
  }
  const int n = static_cast<int>(loaded.size());
  const int m = options.max_photos > 0 ? std::min(options.max_photos, n) : n;
  std::vector<int> used;
  for (int i = 0; i < m; ++i) used.push_back(loaded[(int64_t(2 * i + 1) * n) / (2 * m)]);

  std::vector<PhotoTarget> targets;
  Rgb ref_squared = Rgb::Zero();
  for (int index : used) {
    const Photo& photo = scene.images[index];
    PhotoTarget t;
    t.camera = photo.camera_index;
    t.light = photo.light_index;
    const int w = photo.image.width, h = photo.image.height;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        if (photo.mask.width != 0 && photo.mask.at(x, y, 0) == 0) continue;
        const Rgb ref(photo.image.at(x, y, 0), photo.image.at(x, y, 1), photo.image.at(x, y, 2));
        if (!ref.allFinite()) continue;
        t.pixels.push_back(y * w + x);
        t.ref.push_back(ref);
        ref_squared += ref * ref;
      }
    }
    targets.push_back(std::move(t));
  }
  double num_pixels = 0;
  for (const PhotoTarget& t : targets) num_pixels += static_cast<double>(t.pixels.size());
  if (!(ref_squared > 0).all()) {
    *error = "grid search: the valid pixels of the photos used are black in some channel";
    return false;
  }

  // ---- The working scene: the tracer reads the media at render time.
  Scene work = scene;
  for (Photo& p : work.images) p.image = Image(), p.mask = Image();
  std::string create_error;
  std::unique_ptr<Renderer> renderer = Renderer::Create(work, &create_error);
  if (!renderer) {
    *error = "grid search: " + create_error;
    return false;
  }
  const auto* tracer = static_cast<const VolumePathTracer*>(renderer.get());

  int num_sigma, num_g, num_albedo;
  GridSearchShape(options, &num_sigma, &num_g, &num_albedo);
  const std::vector<double> sigmas =
      GridSearchDensities(num_sigma, options.sigma_min, options.sigma_max);
  const std::vector<double> gs = GridSearchAnisotropies(num_g, options.g_min, options.g_max);
  const std::vector<double> albedos =
      GridSearchAlbedos(num_albedo, options.albedo_min, options.albedo_max);

  // Every albedo factor lives in the bins, so no path may be cut by a bin order: max_order =
  // max_depth keeps every k in its own bin (k <= max_depth).
  const int max_order = options.max_depth > 0 ? options.max_depth : scene.render.max_depth;
  RenderOptions render;
  render.max_depth = max_order;
  // Independent of the photos' own seed: a synthetic capture rendered with the scene's seed
  // must not share random numbers with its candidates.
  render.seed =
      options.seed != 0 ? options.seed : (scene.render.seed ^ 0x9E3779B97F4A7C15ull) + 0x5EED;
  if (render.seed == 0) render.seed = 1;
  // Two independent halves of the samples (PhotoMoments).
  RenderOptions render_b = render;
  render.spp = render_b.spp = options.spp / 2;
  render_b.seed = render.seed * 0x2545F4914F6CDD1Dull + 0x9E37;
  if (render_b.seed == 0 || render_b.seed == render.seed) render_b.seed = render.seed + 1;
  const int threads =
      options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  // Photos are rendered in parallel, one thread each, when there are enough to fill the cores
  // (small images have few tiles); otherwise each render uses every thread.
  const bool photo_parallel = int(targets.size()) >= threads;
  render.threads = render_b.threads = photo_parallel ? 1 : threads;

  const int total_renders = num_sigma * num_g * static_cast<int>(targets.size());
  int renders_done = 0;
  GridSearchResult best;
  best.error = Rgb::Constant(std::numeric_limits<double>::infinity());
  tbb::task_arena arena(threads);

  // The (density, anisotropy) cells are shared out over the processes; each renders its
  // cells' photos and sums their moments in photo order; the sums are exchanged and the search
  // below runs over every cell in order on every process, so its result does not depend on
  // the number of processes.
  const ProcessGroup& group = ProcessGroup::World();
  const int num_cells = num_sigma * num_g;
  const int photos_per_cell = static_cast<int>(targets.size());
  const int total_renders_here =
      photos_per_cell * ((num_cells - group.rank() + group.size() - 1) / group.size());
  auto cell_moments = [&](int cell) {
    const int is = cell / num_g, ig = cell % num_g;
    Medium candidate;
    candidate.sigma_t = Rgb::Constant(sigmas[is]);
    candidate.albedo = Rgb::Ones();
    candidate.phase = GridSearchPhase(Rgb::Constant(gs[ig]));
    for (Tooth& tooth : work.teeth) tooth.enamel = tooth.dentin = candidate;

    std::vector<Moments> photo_moments(targets.size());
    auto render_photo = [&](size_t i) {
      const auto bins_a =
          tracer->RenderAlbedoPowers(targets[i].camera, targets[i].light, max_order, render);
      const auto bins_b =
          tracer->RenderAlbedoPowers(targets[i].camera, targets[i].light, max_order, render_b);
      photo_moments[i] = PhotoMoments(bins_a, bins_b, targets[i], max_order);
    };
    if (photo_parallel) {
      arena.execute([&] {
        tbb::parallel_for(size_t(0), targets.size(), [&](size_t i) { render_photo(i); });
      });
      renders_done += static_cast<int>(targets.size());
      if (options.progress) options.progress(renders_done, total_renders_here);
    } else {
      for (size_t i = 0; i < targets.size(); ++i) {
        render_photo(i);
        if (options.progress) options.progress(++renders_done, total_renders_here);
      }
    }
    // Summed in photo order: the result does not depend on the thread count.
    Moments sum(max_order);
    for (const Moments& pm : photo_moments) sum.Add(pm);
    return sum.Flatten();
  };
  const std::vector<std::vector<double>> cells = group.GatherItems(num_cells, cell_moments);

  for (int is = 0; is < num_sigma; ++is) {
    for (int ig = 0; ig < num_g; ++ig) {
      const Moments sum = Moments::Unflatten(cells[is * num_g + ig], max_order);

      for (double albedo : albedos) {
        const Rgb cr_a = Polynomial(sum.a, albedo);  // Σ C_a ref
        const Rgb cr_b = Polynomial(sum.b, albedo);  // Σ C_b ref
        const Rgb cc = Polynomial(sum.d, albedo);    // Σ C_a C_b
        const Rgb caa = Polynomial(sum.daa, albedo), cbb = Polynomial(sum.dbb, albedo);
        for (int c = 0; c < 3; ++c) {
          double e = 1.0, s = 0.0;
          // The halves' correlation ρ = Σ C_a C_b / sqrt(Σ C_a² Σ C_b²) ≈ 1 / (1 + q), q the
          // per-pixel noise-to-signal variance ratio; over N pixels Σ C_a C_b then has the
          // relative variance (2q + q²) / N.
          const double rho = cc[c] / std::sqrt(caa[c] * cbb[c]);
          const double q = rho > 0 ? 1 / rho - 1 : std::numeric_limits<double>::infinity();
          const bool reliable =
              (2 * q + q * q) / num_pixels <= kMaxRelativeError * kMaxRelativeError;
          if (reliable && cc[c] > 0 && cr_a[c] > 0 && cr_b[c] > 0) {
            // Not clamped at 0: from unbiased sums, E may dip below 0 where the photos are
            // nearly noise-free and matched.
            s = 0.5 * (cr_a[c] + cr_b[c]) / cc[c];
            e = 1.0 - cr_a[c] * cr_b[c] / (cc[c] * ref_squared[c]);
          } else {
            // The render is mostly noise at this spp (e.g. a sharp phase lobe lit from behind):
            // the unbiased ratio is unreliable, and heavy-tailed noise drives it below 0. The
            // plain error of the full render counts that noise as misfit instead.
            const double cr = 0.5 * (cr_a[c] + cr_b[c]);
            const double c2 = 0.25 * (caa[c] + cbb[c] + 2 * cc[c]);
            if (c2 > 0 && cr > 0) {
              s = cr / c2;
              e = 1.0 - cr * s / ref_squared[c];
            }
          }
          if (e < best.error[c]) {
            best.error[c] = e;
            best.scale[c] = s;
            best.albedo[c] = albedo;
            best.sigma_t[c] = sigmas[is];
            best.g[c] = gs[ig];
          }
        }
      }
    }
  }

  best.densities = num_sigma;
  best.anisotropies = num_g;
  best.albedos = num_albedo;
  best.points = num_sigma * num_g * num_albedo;
  best.renders = total_renders;
  best.photos = used;
  best.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  *result = best;
  return true;
}

void ApplyGridSearchResult(const GridSearchResult& result, Scene* scene) {
  Medium medium;
  medium.sigma_t = result.sigma_t;
  medium.albedo = result.albedo;
  medium.phase = GridSearchPhase(result.g);
  for (Tooth& tooth : scene->teeth) tooth.enamel = tooth.dentin = medium;
}

}  // namespace ivory
