// Synthetic captures with known ground truth (the generator behind `ivory_synth`): procedural
// teeth, gums and cavity, the camera/light rig, the literature starting point and perturbed
// "true" parameters, masks, and the files of a capture folder.
//
// WORLD FRAME (millimetres). A right-handed frame fixed to the patient's head:
//   +x  toward the patient's left (so the right of the picture of the center camera);
//   +y  up (toward the nose); upper teeth hang from the gums, their crowns point to -y;
//   +z  out of the mouth, toward the cameras.
// The origin is on the midline at the height of the central incisors' cervical line, on the
// dental arch (the parabola through the teeth's cervical centres, see jaw_layout.h); with one
// tooth it is the centre of that tooth's cervical section. Cameras are OpenCV pinholes (x right,
// y down, z forward) with world_to_camera = [R|t]; they look along about -z with image-down =
// world -y.
//
// Contents:
//   --teeth=1   one maxillary central incisor "11" (canonical frame of tooth_geometry.h = world),
//               no gums, and (unless backdrop = false) a grey Lambertian backdrop "backdrop"
//               (closed 3 mm slab, albedo 0.5, the same in scene and truth: a calibrated grey
//               card) 22 mm behind the tooth's cervical centre, so the silhouette has something
//               lit behind it;
//   --teeth=14  the upper jaw of jaw_layout.h: teeth "11".."17", "21".."27" (FDI), gums "upper",
//               and the dark oral-cavity slab "cavity" behind the arch.
// Files (relative to the capture folder): meshes/NAME_enamel.obj, meshes/NAME_dentin.obj,
// meshes/NAME_dentin_{buccal,proximal,occlusal}.obj, meshes/gums.obj, meshes/cavity.obj or
// meshes/backdrop.obj, masks/CAMERA.png, photos/CAMERA_LIGHT.exr (rendered by the caller),
// scene.json (literature parameters, dentin weights 0: the solver's starting point) and
// truth.json (the perturbed parameters the photos are rendered from). Both name the same
// geometry, photos and masks.
//
// TRUTH. From the literature values (model/literature.h), per tooth i (order of `teeth`) and
// per channel c, with u = a deterministic hash of (seed, stream, parameter, c) uniform in
// [-1, 1] (PerturbationUniform below; streams: enamel 2i, dentin 2i + 1, gums 1000, cavity 2000,
// surface absorption 3000 + i, dentin weights 4000 + i):
//   sigma_t *= exp(0.2 u);  albedo: kappa = -log10(1 - albedo) *= exp(0.2 u);
//   beta = clamp(beta + 0.05 u, 0, 1);  g1, g2 = clamp(g + 0.05 u, -0.95, 0.95);
//   enamel (and gums) surface absorption = 1 - 0.04 (1 + u)   (in [0.92, 1]);
//   cavity albedo *= 1 + 0.15 u (clamped to [0.01, 1]);
//   dentin_weights = (0.3, -0.2, 0.4) + 0.1 u.
#ifndef IVORY_DATA_SYNTHETIC_CAPTURE_H_
#define IVORY_DATA_SYNTHETIC_CAPTURE_H_

#include <cstddef>
#include <cstdint>
#include <string>

#include "data/image.h"
#include "data/scene.h"
#include "model/medium.h"

namespace ivory {

struct SyntheticCaptureOptions {
  int teeth = 1;    // 1 or 14
  int cameras = 3;  // 1..3: center, left, right
  int lights = 54;
  int width = 128;
  int height = 96;
  int spp = 64;       // written to the scene's render settings
  uint64_t seed = 1;  // truth perturbation and render seed
  int max_depth = 64;
  // Geometry resolution (rings x segments per tooth surface).
  int tooth_rings = 48;
  int tooth_segments = 48;
  // Rig (capture_rig.h).
  double camera_distance = 280.0;
  double camera_side_angle_deg = 27.5;
  double light_distance = 1000.0;
  double light_intensity = 0.0;  // 0: chosen for ~0.4 linear radiance on a lit tooth
  // Lights on the whole sphere, alternating between the hemispheres (capture_rig.h): light
  // that has crossed the tooth shows its extinction. With one tooth, turn the backdrop off, or
  // it shadows the lights behind.
  bool full_sphere_lights = false;
  bool backdrop = true;  // --teeth=1 only
  // The starting point (scene.json) of every tooth's enamel and dentin moved away from the
  // literature values: sigma_t *= 1 + start_offset and 1 - albedo *= 1 + start_offset, so that
  // a fit has somewhere to go. In (-1, 1]; 0: the literature start. The
  // truth does not depend on it.
  double start_offset = 0.0;
};

// Builds the capture (literature parameters, dentin weights 0) and its ground truth (same
// geometry, cameras, lights, images; perturbed parameters) in memory, meshes included. Nothing
// is written. False with *error naming the offending option.
bool BuildSyntheticCapture(const SyntheticCaptureOptions& options, Scene* capture, Scene* truth,
                           std::string* error);

// Writes the meshes, masks (RasteriseMask of each camera), scene.json (from `capture`) and
// truth.json (from `truth`) into `dir`, creating it and meshes/, masks/, photos/. Photos are
// the caller's (they need a renderer). The two scenes must name the same files.
bool WriteSyntheticCapture(const std::string& dir, const Scene& capture, const Scene& truth,
                           std::string* error);

// One-channel mask of camera `camera_index`: 1 where the surface seen through the pixel centre
// is a tooth's enamel, 0 elsewhere. Triangles of every mesh are rasterised with pixel-centre
// coverage and a depth buffer; with `occlusion` the gums and diffuse objects hide what is
// behind them (so roots inside the gums are not in the mask), without it only the teeth count.
Image RasteriseMask(const Scene& scene, int camera_index, bool occlusion = true);

// Poisson-Gaussian sensor noise, in place: v -> Poisson(max(v, 0) gain) / gain + N(0, read^2),
// per pixel and channel; deterministic for a seed. gain: photo-electrons per unit of linear
// value; read: standard deviation of the read noise in linear units.
void AddSensorNoise(Image* image, double gain, double read, uint64_t seed);

// The render seed of photo `image` of a capture with seed `seed` (ivory_synth's photos, the
// studies' and the robustness suite's): distinct photos get independent sample streams, so the
// Monte Carlo noise of two photos of one camera is not correlated. Never 0 (0 means "the scene's
// seed" to the renderer).
uint64_t PhotoRenderSeed(uint64_t seed, size_t image);

// The hash-uniform of the truth perturbation: in [-1, 1], a pure function of its arguments.
double PerturbationUniform(uint64_t seed, uint64_t stream, uint64_t parameter, int channel);

// The medium perturbation described above.
Medium PerturbMedium(const Medium& medium, uint64_t seed, uint64_t stream);

}  // namespace ivory

#endif  // IVORY_DATA_SYNTHETIC_CAPTURE_H_
