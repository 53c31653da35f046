// The initialisation of paper §7 (`ivory_solve --init=grid`): a tabulated search over
// (albedo, density, anisotropy) of a homogeneous tooth (enamel = dentin) against the photos,
// per channel, with a scale-invariant error (the light calibration is unknown up to a factor).
//
// Cost. A path with k volume scattering vertices scales as α^k when every tooth medium has
// albedo α, so one render per (density, anisotropy) at albedo 1, binned by k
// (VolumePathTracer::RenderAlbedoPowers), gives the image at every albedo: C(α) = Σ_k bin_k α^k.
// Per channel the error needs only Σ_p C ref = Σ_k α^k A_k and Σ_p C² = Σ_m α^m D_m with
// A_k = Σ_p bin_pk ref_p and D_m = Σ_p Σ_{k+l=m} bin_pk bin_pl, so an albedo costs O(max_depth),
// whatever the number of pixels. The renders themselves are the whole cost: densities x
// anisotropies x photos.
//
// The candidate medium is grey (the same σt and phase in R, G, B): channels are independent,
// so one render answers all three channels, and each channel picks its own best point.
//
// Known approximation: a volume vertex in the gums is counted in k too, so gum-scattered light
// reaching the tooth's pixels gets an extra α per gum vertex. The paper runs this on a single
// tooth (no gums); on a jaw its effect on masked tooth pixels is second order.
#ifndef IVORY_SOLVER_GRID_SEARCH_INIT_H_
#define IVORY_SOLVER_GRID_SEARCH_INIT_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "data/scene.h"
#include "model/medium.h"
#include "model/rgb.h"

namespace ivory {

struct GridSearchOptions {
  // Grid size. densities / anisotropies 0: chosen from total_points (GridSearchShape); the
  // albedo count is then total_points / (densities * anisotropies) (at least 2).
  int total_points = 50000;
  int densities = 0;
  int anisotropies = 0;
  double sigma_min = 0.05;  // extinction, 1/mm, log-spaced
  double sigma_max = 20.0;
  // Mean cosine of the phase function (GridSearchPhase), uniform; within [-0.85, 0.95].
  double g_min = 0.0;
  double g_max = 0.95;
  // Albedos uniform in kappa = -log10(1 - albedo) (the optimiser's own albedo variable).
  double albedo_min = 0.3;
  double albedo_max = 0.9999;
  int spp = 8;        // per pixel and candidate render; even: two independent halves (below)
  int max_depth = 0;  // 0: the scene's render.max_depth (what the solver renders with)
  uint64_t seed = 0;  // 0: derived from the scene's render.seed, but not equal to it
  int threads = 0;    // 0: every core
  // Photos used: an evenly spread subset of at most this many (<= 0: all), to keep it fast.
  int max_photos = 6;
  // After each render: (renders done, renders total).
  std::function<void(int done, int total)> progress;
};

struct GridSearchResult {
  Rgb albedo = Rgb::Zero();
  Rgb sigma_t = Rgb::Zero();
  Rgb g = Rgb::Zero();      // mean cosine; the phase is GridSearchPhase(g)
  Rgb error = Rgb::Ones();  // best scale-invariant relative error per channel
  Rgb scale = Rgb::Zero();  // its best scale: photo ≈ scale * render (light calibration)
  double seconds = 0;
  int points = 0;  // grid points evaluated per channel
  int densities = 0, anisotropies = 0, albedos = 0;
  int renders = 0;
  std::vector<int> photos;  // indices into scene.images that were used
};

// The grid shape used for total_points when densities/anisotropies are 0: the renders
// (densities x anisotropies) are the cost and albedos are nearly free, so most points go to
// the albedo axis: densities ≈ 0.4 N^{1/3}, anisotropies ≈ 0.2 N^{1/3} (50000 -> 15 x 7 x 476).
void GridSearchShape(const GridSearchOptions& options, int* densities, int* anisotropies,
                     int* albedos);

// The axes of the grid (exactly the values searched).
std::vector<double> GridSearchDensities(int count, double sigma_min, double sigma_max);
std::vector<double> GridSearchAnisotropies(int count, double g_min, double g_max);
std::vector<double> GridSearchAlbedos(int count, double albedo_min, double albedo_max);

// The phase of a grid candidate with mean cosine g (per channel): two lobes on either side of
// g, beta = 0.9, g1 = g + 0.1 (1 - beta) / beta, g2 = g - 0.1, so beta g1 + (1 - beta) g2 = g
// and the shape stays close to a single HG(g) (no lobe sharper than HG(g + 0.011): a sharper
// lobe would make the NEE noisy). What was searched is then exactly what is applied. Not
// g1 = g2: the two lobes' gradients would be identical and the optimiser could never separate
// them; beta = 0.9 is well inside the sigmoid's range. Valid for -0.85 <= g <= 0.95 (the
// options' limits), where |g1|, |g2| < 0.97.
TwoLobePhase GridSearchPhase(const Rgb& g);

// Per channel c, over the grid: minimise E_c = Σ_valid (s C_c − ref_c)² / Σ_valid ref_c², with
// the best scale s = Σ C ref / Σ C² (so E_c = 1 − (Σ C ref)² / (Σ C² Σ ref²)), C the render of
// `scene` with every tooth's enamel and dentin replaced by the candidate. The spp are split in
// two independent renders a, b, and E is estimated as 1 − (Σ C_a ref)(Σ C_b ref) /
// (Σ C_a C_b Σ ref²): unbiased sums, where the plain Σ C² would add the render variance and
// favour dark, smooth candidates. Where a candidate's render is too noisy for that (relative
// error of Σ C_a C_b over 10%), the plain estimate is used, counting the noise as misfit.
// So E can be slightly negative, and the reported minimum is optimistic (the least of many
// noisy values); the photos' own noise sets its floor. Gums, diffuse objects
// and surfaces keep their parameters. Valid pixels: mask nonzero (all pixels without a mask).
// `scene` must have cameras, lights, teeth, meshes and photos loaded at their cameras'
// resolution. Deterministic for a seed, whatever the thread count and the number of processes
// (collective over ProcessGroup::World(): the grid's renders are shared out). False with
// *error when the scene or the options cannot be searched.
bool GridSearchInitialization(const Scene& scene, const GridSearchOptions& options,
                              GridSearchResult* result, std::string* error);

// Writes the result into every tooth. Enamel and dentin both get the homogeneous medium found
// (the paper's "virtual homogeneous tooth": the search cannot tell them apart, and the
// optimiser separates them from there), with phase GridSearchPhase(result.g).
void ApplyGridSearchResult(const GridSearchResult& result, Scene* scene);

}  // namespace ivory

#endif  // IVORY_SOLVER_GRID_SEARCH_INIT_H_
