// The admissible set of the dentin shape (ARCHITECTURE.md §6, issue 14): every iterate of a
// solve keeps each tooth's deformed dentin D(c) = B0 + Σk ck ΔBk inside its enamel, the
// condition LoadScene checks on the file's weights (IsNestedInside: no crossing triangles, a
// vertex inside). A step that would leave the set is shrunk by the minimiser.
#ifndef IVORY_SOLVER_DENTIN_ADMISSIBILITY_H_
#define IVORY_SOLVER_DENTIN_ADMISSIBILITY_H_

#include <string>
#include <vector>

#include "data/scene.h"
#include "model/dentin_blend_shape.h"
#include "model/parameter_layout.h"

namespace ivory {

class DentinAdmissibility {
 public:
  // `scene` (its meshes loaded) must outlive this; `layout` = LayoutOf(scene).
  DentinAdmissibility(const Scene& scene, const ParameterLayout& layout);

  // Whether the teeth with dentin modes have their dentin inside their enamel at the weights of
  // the unconstrained vector `u` (layout order); false with *why naming the tooth.
  bool Admissible(const std::vector<double>& u, std::string* why = nullptr) const;
  bool empty() const { return teeth_.empty(); }  // no tooth has modes: always admissible
  // For a layout index of a dentin weight: the largest vertex displacement of its mode per unit
  // weight (mm, the scene's unit); 0 for any other index or a mode the tooth lacks.
  double MillimetresPerUnitWeight(int layout_index) const;

 private:
  struct ToothShape {
    const Tooth* tooth;
    int weights;  // layout offset of the tooth's dentin weights
    DentinBlendShape shape;
  };
  std::vector<ToothShape> teeth_;
};

}  // namespace ivory

#endif  // IVORY_SOLVER_DENTIN_ADMISSIBILITY_H_
