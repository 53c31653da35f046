// Export of a scene to Blender Cycles (`ivory_export --format=blender`): one self-contained
// Python script that Debian's `blender -b --factory-startup --python SCRIPT` turns into the
// scene and renders to CAMERA_LIGHT.exr (linear), the names ivory_render writes
// (../shared/design/scene-format.md).
//
// What maps exactly and what is approximated (README "Export to Blender"):
//  - exact: meshes (the dentin at its blend weights), OpenCV cameras (focal length, principal
//    point, pixel aspect), point lights (Cycles watts = 4π x radiant intensity, radius 0),
//    box-filtered pixels, the thin non-refracting boundary (a Fresnel mix of a mirror and a
//    straight-through transparent BSDF tinted by the absorption, η from both sides), per-channel
//    σs and σa of homogeneous media, Lambertian proxies, the black background;
//  - the dentin: Cycles adds overlapping volumes, so the dentin object carries the dentin's
//    coefficients minus the enamel's (exact when the dentin's σs and σa are at least the
//    enamel's in every channel, as in real teeth; a negative difference is clamped to 0 and
//    reported); its scattering mixes with the enamel's by σs, so the dentin's phase is exact
//    only when both media share it;
//  - the phase: Cycles 3.4 does not render two Volume Scatter closures of one shader as their
//    mixture (measured: two identical lobes at β = 1/2 render 1.96x brighter than the one lobe),
//    so a two-lobe phase becomes the one HG lobe of the same mean cosine β g1 + (1 − β) g2,
//    its channels' mean (one lobe with g equal in the three channels is exact);
//  - not carried: the sigmoid blend of albedo and phase near the dentin surface (it acts only
//    where the two media differ in albedo or phase), absorption textures (their mean), the
//    priority of teeth over gums where meshes overlap (Cycles adds the two media there).
#ifndef IVORY_DATA_BLENDER_EXPORT_H_
#define IVORY_DATA_BLENDER_EXPORT_H_

#include <string>
#include <vector>

#include "data/scene.h"

namespace ivory {

struct BlenderExportOptions {
  int threads = 0;  // Cycles render threads written into the script (0: every core)
};

struct BlenderExport {
  std::string script;                  // the Python source
  std::vector<std::string> warnings;   // approximations this scene needs (empty: exact)
};

// Builds the script for `scene` (meshes loaded). The script renders every `images` entry, or
// every camera x light pair when there are none, at render.spp with seed render.seed; its
// command line (after `--`) may override --spp, --seed, --threads, --images=CAM:LIGHT,...,
// --out=DIR (default: the working folder) and add --save_blend=FILE.
BlenderExport ExportBlenderScript(const Scene& scene, const BlenderExportOptions& options);

}  // namespace ivory

#endif  // IVORY_DATA_BLENDER_EXPORT_H_
