#include "model/dentin_blend_shape.h"

#include <cassert>
#include <utility>

namespace ivory {

bool DentinBlendShape::Init(const std::vector<Eigen::Vector3d>& base,
                            const std::vector<std::vector<Eigen::Vector3d>>& modes,
                            std::string* error) {
  if (base.empty()) {
    if (error) *error = "dentin blend shape: the base mesh has no vertices";
    return false;
  }
  if (modes.size() > static_cast<size_t>(kMaxModes)) {
    if (error) {
      *error = "dentin blend shape: " + std::to_string(modes.size()) + " modes given, at most " +
               std::to_string(kMaxModes) + " are supported";
    }
    return false;
  }
  for (size_t k = 0; k < modes.size(); ++k) {
    if (modes[k].size() != base.size()) {
      if (error) {
        *error = "dentin blend shape: mode " + std::to_string(k) + " has " +
                 std::to_string(modes[k].size()) + " vertices, the base mesh has " +
                 std::to_string(base.size());
      }
      return false;
    }
  }
  std::vector<std::vector<Eigen::Vector3d>> deltas(modes.size());
  for (size_t k = 0; k < modes.size(); ++k) {
    deltas[k].resize(base.size());
    for (size_t i = 0; i < base.size(); ++i) deltas[k][i] = modes[k][i] - base[i];
  }
  base_ = base;
  deltas_ = std::move(deltas);
  return true;
}

const Eigen::Vector3d& DentinBlendShape::delta(int mode, int vertex) const {
  assert(mode >= 0 && mode < num_modes());
  assert(vertex >= 0 && vertex < num_vertices());
  return deltas_[mode][vertex];
}

void DentinBlendShape::Deform(const Eigen::Vector3d& weights,
                              std::vector<Eigen::Vector3d>* positions) const {
  positions->resize(base_.size());
  for (size_t i = 0; i < base_.size(); ++i) {
    Eigen::Vector3d p = base_[i];
    for (int k = 0; k < num_modes(); ++k) p += weights[k] * deltas_[k][i];
    (*positions)[i] = p;
  }
}

}  // namespace ivory
