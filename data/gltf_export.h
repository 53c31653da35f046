// Export of a scene to glTF 2.0 for real-time engines (`ivory_export --format=gltf`): the meshes
// (metres, as glTF requires; the dentin at its blend weights), the cameras, and per medium a
// transmissive dielectric material with KHR_materials_transmission, KHR_materials_ior and
// KHR_materials_volume.
//
// The approximation (README "Export to glTF"): glTF's volume only attenuates (Beer–Lambert,
// T = attenuationColor^(x / attenuationDistance)); it does not scatter. A scattering medium is
// exported with the attenuation of diffusion theory's effective transport coefficient,
// σ_tr = sqrt(3 σa (σa + σs (1 − ḡ))), ḡ the phase's mean cosine — the rate at which light deep in
// the medium decays — so that thick parts look as deep as they are; single scattering, the
// glow of translucency and the sigmoid blend are lost. The surface absorption tints the
// transmitted light (baseColorFactor; a texture is exported as its mean); the principal point is
// dropped (glTF cameras are centred). Lights are not exported.
#ifndef IVORY_DATA_GLTF_EXPORT_H_
#define IVORY_DATA_GLTF_EXPORT_H_

#include <string>
#include <vector>

#include "data/scene.h"

namespace ivory {

struct GltfExport {
  std::string json;                  // the .gltf document; its buffer is `bin_name`
  std::string bin;                   // the binary buffer (little-endian floats and indices)
  std::vector<std::string> warnings;  // approximations this scene needs
};

// σ_tr per channel, 1/mm (see above).
Rgb EffectiveTransportCoefficient(const Medium& medium);

// Builds the document for `scene` (meshes loaded); the buffer is referenced as `bin_name`.
GltfExport ExportGltf(const Scene& scene, const std::string& bin_name);

}  // namespace ivory

#endif  // IVORY_DATA_GLTF_EXPORT_H_
