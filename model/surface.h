// The thin, non-refracting dielectric layer on the outer boundary of a tooth or of the gums
// (ARCHITECTURE.md §3, paper eq. 1–2).
#ifndef IVORY_MODEL_SURFACE_H_
#define IVORY_MODEL_SURFACE_H_

#include <string>
#include <vector>

#include "model/rgb.h"

namespace ivory {

// An RGB absorption texture over the mesh's UVs, texel (x, y) at data[y * width + x];
// v = 0 is the first row. Looked up bilinearly with clamping at the borders.
struct AbsorptionTexture {
  int width = 0;
  int height = 0;
  std::vector<Rgb> texels;
  bool empty() const { return texels.empty(); }
};

struct Surface {
  double eta = 1.631;
  Rgb absorption = Rgb::Ones();  // used when `texture_file` is empty
  std::string texture_file;      // as written in the scene file (relative to it)
  AbsorptionTexture texture;     // loaded texels when texture_file is set
};

}  // namespace ivory

#endif  // IVORY_MODEL_SURFACE_H_
