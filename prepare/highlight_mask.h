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
//
// Near-white teeth (real ones) have |UV| at 3-10 % of S, below the chroma noise of a photo, and
// k|UV| is then no estimate of the diffuse S. A second estimate uses space instead of colour:
// a point light's highlight is small and compact while diffuse shading varies smoothly, so the
// grey-scale opening of S (erosion then dilation over a window wider than a highlight, inside
// the mask) is the diffuse S with the highlight removed, and the spatial share is
// (S - opening) / S. It is colour-blind: it also finds the coloured glints a translucent tooth
// shows (light that went through the tooth and was reflected inside), which the SUV share, seeing
// only the light's colour, cannot. Where the photo's diffuse chroma 1/k is high enough to trust,
// the default (kAuto) asks both shares to exceed the threshold, which removes the spatial
// estimate's false positives on bright diffuse ridges; otherwise the spatial share alone.
#ifndef IVORY_PREPARE_HIGHLIGHT_MASK_H_
#define IVORY_PREPARE_HIGHLIGHT_MASK_H_

#include <Eigen/Core>
#include <string>

#include "data/image.h"

namespace ivory {

enum class HighlightMethod {
  kAuto,     // kSuv and kSpatial both where 1/k >= min_chroma, kSpatial otherwise
  kSuv,      // the SUV share alone (Mallick et al. 2005)
  kSpatial,  // the spatial share alone
};

struct HighlightOptions {
  Eigen::Vector3d light_color = Eigen::Vector3d::Ones();  // linear RGB, any scale
  HighlightMethod method = HighlightMethod::kAuto;
  // A pixel is a highlight where its specular share (SUV: (S - k |UV|) / S; spatial:
  // (S - opening) / S) exceeds this.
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
  // The spatial estimate: the opening of the smoothed S over a (2 window_radius + 1)^2 square of
  // valid pixels, against the pixel's own S. The window must be wider than a highlight (a
  // highlight wider than it survives the opening and is missed) and narrower than the tooth's
  // diffuse features (a ridge narrower than it is removed and flagged). Both scale with the
  // tooth's size in the photo, so 0 (the default) takes the radius from the mask:
  // window_scale times the median, over the valid pixels, of their chessboard distance to the
  // nearest invalid pixel (or the image's edge), rounded, at least 1.
  int window_radius = 0;
  // 1.25 keeps the radius 5 tuned on the tests' sphere tooth (33 pixels across: median
  // distance 4); an incisor's crown 60 pixels wide gets 11.
  double window_scale = 1.25;
  // kAuto: the SUV share is used too where the diffuse chroma 1/k is at least this (yellow
  // media ~0.35, near-white literature-like ones 0.02-0.03).
  double min_chroma = 0.2;
};

struct HighlightResult {
  Image highlights;          // one channel: 1 highlight, 0 not (only where the input mask is valid)
  Image valid;               // one channel: input mask valid and not a highlight
  double diffuse_ratio = 0;  // k used
  bool used_suv = false, used_spatial = false;  // the shares that were thresholded
  int window_radius = 0;                        // the spatial share's, when used
  int highlight_pixels = 0;
  int valid_pixels_in = 0;
};

// The rotation whose first row is the unit light colour (S) and whose other rows (U, V) complete
// an orthonormal basis; rows are SUV axes in RGB.
Eigen::Matrix3d SuvRotation(const Eigen::Vector3d& light_color);

// Highlights of a linear RGB photo. `mask`: one or more channels, valid where the first is
// nonzero, or nullptr (all valid). False with an error when the sizes differ or the light colour
// is not a positive RGB triple, or an option is out of range.
bool DetectHighlights(const Image& linear_rgb, const Image* mask, const HighlightOptions& options,
                      HighlightResult* result, std::string* error);

// A picture a person can check: the photo (sRGB, scaled so that its 99th-percentile pixel is
// near white), highlights tinted magenta, pixels outside the input mask darkened to a third.
Image HighlightCheckImage(const Image& linear_rgb, const Image* mask,
                          const HighlightResult& result);

}  // namespace ivory

#endif  // IVORY_PREPARE_HIGHLIGHT_MASK_H_
