// The absorption a(x) of a surface layer at a hit: a constant, or a bilinear lookup into a UV
// texture. The texel weights are exposed because the gradient pass needs them (∂a/∂a_i = w_i).
#ifndef IVORY_MODEL_ABSORPTION_LOOKUP_H_
#define IVORY_MODEL_ABSORPTION_LOOKUP_H_

#include <Eigen/Core>

#include "model/surface.h"

namespace ivory {

struct TexelWeights {
  int index[4];
  double weight[4];
};

// Bilinear footprint of uv (texel centres at (i + 0.5) / width), clamped at the borders, with
// u wrapping (the UV seam runs around the tooth) and v clamped.
TexelWeights BilinearTexelWeights(const AbsorptionTexture& texture, const Eigen::Vector2d& uv);

// a(x): the constant absorption, or the texture at uv.
Rgb SurfaceAbsorption(const Surface& surface, const Eigen::Vector2d& uv);

}  // namespace ivory

#endif  // IVORY_MODEL_ABSORPTION_LOOKUP_H_
