// What both exporters (Blender, glTF) take from a scene the same way.
#ifndef IVORY_DATA_EXPORT_GEOMETRY_H_
#define IVORY_DATA_EXPORT_GEOMETRY_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "data/scene.h"

namespace ivory {

// The tooth's dentin vertices at its blend weights (B0 + Σ c_k ΔB_k); B0 when it has no modes.
// False (and B0) when the modes do not match the mesh, with *error saying why.
bool DentinAtWeights(const Tooth& tooth, std::vector<Eigen::Vector3d>* positions,
                     std::string* error);

// The surface's absorption; for a texture, the mean of its texels.
Rgb MeanAbsorption(const Surface& surface);

}  // namespace ivory

#endif  // IVORY_DATA_EXPORT_GEOMETRY_H_
