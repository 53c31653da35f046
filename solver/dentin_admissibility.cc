#include "solver/dentin_admissibility.h"

#include <glog/logging.h>

#include <algorithm>

#include "data/mesh.h"
#include "model/parameter_transforms.h"

namespace ivory {

DentinAdmissibility::DentinAdmissibility(const Scene& scene, const ParameterLayout& layout) {
  for (size_t t = 0; t < scene.teeth.size(); ++t) {
    const Tooth& tooth = scene.teeth[t];
    if (tooth.dentin_modes.empty()) continue;
    ToothShape s;
    s.tooth = &tooth;
    s.weights = layout.ToothDentinWeights(static_cast<int>(t));
    std::vector<std::vector<Eigen::Vector3d>> modes;
    for (const TriangleMesh& m : tooth.dentin_modes) modes.push_back(m.positions);
    std::string error;
    CHECK(s.shape.Init(tooth.dentin_mesh.positions, modes, &error))
        << "tooth " << tooth.name << ": " << error << " (the scene loader checks this)";
    teeth_.push_back(std::move(s));
  }
}

bool DentinAdmissibility::Admissible(const std::vector<double>& u, std::string* why) const {
  TriangleMesh deformed;
  for (const ToothShape& s : teeth_) {
    Eigen::Vector3d c;
    for (int k = 0; k < 3; ++k) {
      CHECK_LT(size_t(s.weights + k), u.size());
      c[k] = ToPhysical(ParameterKind::kBlendWeight, u[s.weights + k]);
    }
    deformed.triangles = s.tooth->dentin_mesh.triangles;
    s.shape.Deform(c, &deformed.positions);
    std::string reason;
    if (!IsNestedInside(deformed, s.tooth->enamel_mesh, &reason)) {
      if (why) {
        *why = "tooth " + s.tooth->name + ": dentin weights (" + std::to_string(c[0]) + ", " +
               std::to_string(c[1]) + ", " + std::to_string(c[2]) +
               ") put the dentin outside the enamel: " + reason;
      }
      return false;
    }
  }
  return true;
}

double DentinAdmissibility::MillimetresPerUnitWeight(int layout_index) const {
  for (const ToothShape& s : teeth_) {
    const int mode = layout_index - s.weights;
    if (mode < 0 || mode >= 3) continue;
    if (mode >= s.shape.num_modes()) return 0;
    double largest = 0;
    for (int v = 0; v < s.shape.num_vertices(); ++v) {
      largest = std::max(largest, s.shape.delta(mode, v).norm());
    }
    return largest;
  }
  return 0;
}

}  // namespace ivory
