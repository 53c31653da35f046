// The differentiable parameters of a capture, listed in one place: which scalar of the
// parameter vector x is which physical quantity (ARCHITECTURE.md §5). Every optical quantity is
// an RGB triple stored as three consecutive scalars (R, G, B).
//
// Per tooth t, in this order:   enamel {sigma_t, albedo, beta, g1, g2}   15
//                               dentin {sigma_t, albedo, beta, g1, g2}   15
//                               dentin_weights c1..c3                     3
//                               surface absorption: constant RGB          3
//                                 or one RGB per texel of its texture     3 W H
// Per gums g:                   medium {sigma_t, albedo, beta, g1, g2}   15
//                               surface absorption                        3 or 3 W H
// Per diffuse proxy d:          albedo                                    3
#ifndef IVORY_MODEL_PARAMETER_LAYOUT_H_
#define IVORY_MODEL_PARAMETER_LAYOUT_H_

#include <string>
#include <vector>

#include "model/parameter_transforms.h"

namespace ivory {

enum class MediumParameter { kSigmaT = 0, kAlbedo = 1, kBeta = 2, kG1 = 3, kG2 = 4 };
constexpr int kMediumParameters = 5;
constexpr int kMediumScalars = 3 * kMediumParameters;

// What the layout needs to know of a scene: names and texture sizes (0 texels: constant).
struct LayoutDescription {
  struct Object {
    std::string name;
    int absorption_texels = 0;
  };
  std::vector<Object> teeth;
  std::vector<Object> gums;
  std::vector<std::string> diffuse;
};

// A contiguous group of scalars that the solver treats as one parameter block.
struct ParameterBlock {
  std::string name;  // e.g. "teeth[0].enamel"
  int offset = 0;
  int size = 0;
};

class ParameterLayout {
 public:
  ParameterLayout() = default;
  explicit ParameterLayout(const LayoutDescription& description);

  int size() const { return size_; }

  // Offsets of the first (red) scalar of an RGB triple, or of the three dentin weights.
  int ToothMedium(int tooth, bool dentin, MediumParameter p) const {
    return teeth_[tooth].offset + (dentin ? kMediumScalars : 0) + 3 * static_cast<int>(p);
  }
  int ToothDentinWeights(int tooth) const { return teeth_[tooth].offset + 2 * kMediumScalars; }
  // Texel i's triple is at ToothAbsorption(t) + 3 i.
  int ToothAbsorption(int tooth) const { return teeth_[tooth].offset + 2 * kMediumScalars + 3; }
  int GumsMedium(int gums, MediumParameter p) const {
    return gums_[gums].offset + 3 * static_cast<int>(p);
  }
  int GumsAbsorption(int gums) const { return gums_[gums].offset + kMediumScalars; }
  int DiffuseAlbedo(int diffuse) const { return diffuse_offset_ + 3 * diffuse; }

  // The transform that maps the optimiser's variable to scalar i's physical value.
  ParameterKind kind(int i) const { return kinds_[i]; }
  // Key path of scalar i as in the scene file, e.g. "teeth[0].enamel.sigma_t[2]".
  const std::string& name(int i) const { return names_[i]; }
  const std::vector<ParameterBlock>& blocks() const { return blocks_; }

 private:
  struct ObjectRange {
    int offset = 0;
  };
  void Append(const std::string& name, ParameterKind kind, int count);

  int size_ = 0;
  int diffuse_offset_ = 0;
  std::vector<ObjectRange> teeth_;
  std::vector<ObjectRange> gums_;
  std::vector<ParameterKind> kinds_;
  std::vector<std::string> names_;
  std::vector<ParameterBlock> blocks_;
};

}  // namespace ivory

#endif  // IVORY_MODEL_PARAMETER_LAYOUT_H_
