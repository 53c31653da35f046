#include "model/parameter_layout.h"

namespace ivory {
namespace {

const char* const kMediumNames[kMediumParameters] = {"sigma_t", "albedo", "phase.beta", "phase.g1",
                                                     "phase.g2"};
const ParameterKind kMediumKinds[kMediumParameters] = {ParameterKind::kSigmaT,
                                                       ParameterKind::kAlbedo, ParameterKind::kBeta,
                                                       ParameterKind::kG, ParameterKind::kG};

}  // namespace

void ParameterLayout::Append(const std::string& name, ParameterKind kind, int count) {
  for (int i = 0; i < count; ++i) {
    kinds_.push_back(kind);
    names_.push_back(name + "[" + std::to_string(i) + "]");
  }
  size_ += count;
}

ParameterLayout::ParameterLayout(const LayoutDescription& d) {
  auto append_medium = [this](const std::string& prefix) {
    const int offset = size_;
    for (int p = 0; p < kMediumParameters; ++p) {
      Append(prefix + "." + kMediumNames[p], kMediumKinds[p], 3);
    }
    blocks_.push_back({prefix, offset, kMediumScalars});
  };
  auto append_absorption = [this](const std::string& prefix, int texels) {
    const int offset = size_;
    if (texels == 0) {
      Append(prefix + ".absorption", ParameterKind::kAbsorption, 3);
    } else {
      for (int t = 0; t < texels; ++t) {
        Append(prefix + ".absorption_texture[" + std::to_string(t) + "]",
               ParameterKind::kAbsorption, 3);
      }
    }
    blocks_.push_back({prefix, offset, size_ - offset});
  };
  for (size_t i = 0; i < d.teeth.size(); ++i) {
    const std::string prefix = "teeth[" + std::to_string(i) + "]";
    teeth_.push_back({size_});
    append_medium(prefix + ".enamel");
    append_medium(prefix + ".dentin");
    const int offset = size_;
    Append(prefix + ".dentin_weights", ParameterKind::kBlendWeight, 3);
    blocks_.push_back({prefix + ".dentin_weights", offset, 3});
    append_absorption(prefix + ".surface", d.teeth[i].absorption_texels);
  }
  for (size_t i = 0; i < d.gums.size(); ++i) {
    const std::string prefix = "gums[" + std::to_string(i) + "]";
    gums_.push_back({size_});
    append_medium(prefix + ".medium");
    append_absorption(prefix + ".surface", d.gums[i].absorption_texels);
  }
  diffuse_offset_ = size_;
  for (size_t i = 0; i < d.diffuse.size(); ++i) {
    const std::string prefix = "diffuse[" + std::to_string(i) + "]";
    const int offset = size_;
    Append(prefix + ".albedo", ParameterKind::kDiffuseAlbedo, 3);
    blocks_.push_back({prefix, offset, 3});
  }
}

}  // namespace ivory
