// Specular highlight masks (issue 18, part 3): Mallick, Zickler, Kriegman and Belhumeur, "Beyond
// Lambert: reconstructing specular surfaces using color", CVPR 2005 — the SUV colour space.
//
// A dielectric's pixel is a sum of a diffuse part d b (b the body colour, d its shading) and a
// specular part m l (l the light's colour: the interface reflects light unchanged). Rotating RGB
// so that the first axis S is along l, the other two (U, V) see only the diffuse part:
//   S = d S(b) + m |l|,   |UV| = d |UV(b)|.
// For one body colour the diffuse ratio k = S(b) / |UV(b)| is a constant, so
//   specular estimate  m |l| = S - k |UV|,    specular share  = (S - k |UV|) / S.
// The share is what is thresholded: it is 0 on diffuse pixels whatever their brightness (shading
// and light intensity cancel), and rises toward 1 as the highlight dominates, so one threshold
// works across a photo's exposure and across lights. k is estimated from the photo itself as a
// low percentile of S / |UV| over the valid, lit pixels: highlights only raise the ratio, so
// they cannot pull a low percentile up, while the variation of the body colour over a tooth
// (bluish incisal edge, yellow cervical third) raises it on a minority of pixels that the
// threshold must then tolerate.
#ifndef IVORY_PREPARE_HIGHLIGHT_MASK_H_
#define IVORY_PREPARE_HIGHLIGHT_MASK_H_

#include <Eigen/Core>
#include <string>

#include "data/image.h"

namespace ivory {

struct HighlightOptions {
  Eigen::Vector3d light_color = Eigen::Vector3d::Ones();  // linear RGB, any scale
  // A pixel is a highlight where its specular share (S - k |UV|) / S exceeds this.
  double threshold = 0.25;
  // k: > 0 given; 0: the `ratio_percentile` of S / |UV| over the valid lit pixels.
  double diffuse_ratio = 0;
  double ratio_percentile = 0.25;
  // Pixels darker than this fraction of the 99th percentile of S are never highlights (their
  // ratio is noise) and do not enter k's estimate.
  double min_brightness = 0.02;
  // S, U and V are averaged over the (2 radius + 1)^2 valid pixels around each pixel before the
  // share is taken: near-white teeth have little chroma (|UV| a few % of S), so sensor (or Monte
  // Carlo) noise would otherwise dominate |UV|. U and V are averaged signed, before the norm,
  // which noise would bias upward. 0: per pixel.
  int smoothing_radius = 1;
};

struct HighlightResult {
  Image highlights;          // one channel: 1 highlight, 0 not (only where the input mask is valid)
  Image valid;               // one channel: input mask valid and not a highlight
  double diffuse_ratio = 0;  // k used
  int highlight_pixels = 0;
  int valid_pixels_in = 0;
};

// The rotation whose first row is the unit light colour (S) and whose other rows (U, V) complete
// an orthonormal basis; rows are SUV axes in RGB.
Eigen::Matrix3d SuvRotation(const Eigen::Vector3d& light_color);

// Highlights of a linear RGB photo. `mask`: one or more channels, valid where the first is
// nonzero, or nullptr (all valid). False with an error when the sizes differ or the light colour
// is not a positive RGB triple.
bool DetectHighlights(const Image& linear_rgb, const Image* mask, const HighlightOptions& options,
                      HighlightResult* result, std::string* error);

// A picture a person can check: the photo (sRGB, scaled so that its 99th-percentile pixel is
// near white), highlights tinted magenta, pixels outside the input mask darkened to a third.
Image HighlightCheckImage(const Image& linear_rgb, const Image* mask,
                          const HighlightResult& result);

}  // namespace ivory

#endif  // IVORY_PREPARE_HIGHLIGHT_MASK_H_
