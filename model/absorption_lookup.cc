#include "model/absorption_lookup.h"

#include <algorithm>
#include <cmath>

namespace ivory {

TexelWeights BilinearTexelWeights(const AbsorptionTexture& texture, const Eigen::Vector2d& uv) {
  const int w = texture.width;
  const int h = texture.height;
  const double x = uv.x() * w - 0.5;
  const double y = std::clamp(uv.y(), 0.0, 1.0) * h - 0.5;
  const double x0f = std::floor(x);
  const double y0f = std::floor(y);
  const double fx = x - x0f;
  const double fy = y - y0f;
  auto wrap = [w](int i) { return ((i % w) + w) % w; };
  auto clamp_y = [h](int j) { return std::clamp(j, 0, h - 1); };
  const int x0 = wrap(static_cast<int>(x0f));
  const int x1 = wrap(static_cast<int>(x0f) + 1);
  const int y0 = clamp_y(static_cast<int>(y0f));
  const int y1 = clamp_y(static_cast<int>(y0f) + 1);
  TexelWeights tw;
  tw.index[0] = y0 * w + x0;
  tw.index[1] = y0 * w + x1;
  tw.index[2] = y1 * w + x0;
  tw.index[3] = y1 * w + x1;
  tw.weight[0] = (1 - fx) * (1 - fy);
  tw.weight[1] = fx * (1 - fy);
  tw.weight[2] = (1 - fx) * fy;
  tw.weight[3] = fx * fy;
  return tw;
}

Rgb SurfaceAbsorption(const Surface& surface, const Eigen::Vector2d& uv) {
  if (surface.texture.empty()) return surface.absorption;
  const TexelWeights tw = BilinearTexelWeights(surface.texture, uv);
  Rgb a = Rgb::Zero();
  for (int k = 0; k < 4; ++k) a += tw.weight[k] * surface.texture.texels[tw.index[k]];
  return a;
}

}  // namespace ivory
