#include "data/export_geometry.h"

#include "model/dentin_blend_shape.h"

namespace ivory {

bool DentinAtWeights(const Tooth& tooth, std::vector<Eigen::Vector3d>* positions,
                     std::string* error) {
  *positions = tooth.dentin_mesh.positions;
  if (tooth.dentin_modes.empty()) return true;
  std::vector<std::vector<Eigen::Vector3d>> modes;
  for (const TriangleMesh& m : tooth.dentin_modes) modes.push_back(m.positions);
  DentinBlendShape shape;
  if (!shape.Init(tooth.dentin_mesh.positions, modes, error)) return false;
  shape.Deform(tooth.dentin_weights, positions);
  return true;
}

Rgb MeanAbsorption(const Surface& surface) {
  if (surface.texture_file.empty() || surface.texture.texels.empty()) return surface.absorption;
  Rgb sum = Rgb::Zero();
  for (const Rgb& t : surface.texture.texels) sum += t;
  return sum / double(surface.texture.texels.size());
}

}  // namespace ivory
