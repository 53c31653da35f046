// A picture to judge a fit by eye: photo | fit | signed difference, side by side.
#ifndef IVORY_SOLVER_SIDE_BY_SIDE_H_
#define IVORY_SOLVER_SIDE_BY_SIDE_H_

#include <string>
#include <vector>

#include "data/image.h"
#include "model/rgb.h"

namespace ivory {

struct SideBySideOptions {
  // Each panel is the camera's resolution times this (nearest neighbour), so that the small
  // fits of a downsampled solve are visible. >= 1.
  int upscale = 1;
  // Linear scale applied to photo and fit alike before sRGB encoding; <= 0: 1 / the 99th
  // percentile of the photo's valid pixels (each pixel's largest channel).
  double exposure = 0.0;
  // |difference| shown at full colour; <= 0: the 99th percentile of |difference| over the
  // valid pixels.
  double difference_scale = 0.0;
};

constexpr int kSideBySideSeparator = 2;  // pixels between panels, not scaled by `upscale`

// Display colours (sRGB-encoded values in [0, 1]) of the difference panel. The difference is
// fit − photo, averaged over the channels, divided by the scale and clamped to [-1, 1]: white at
// 0, towards red where the fit is brighter, towards blue where it is darker.
Rgb DifferenceColor(double t);
// Masked-out pixels of the difference panel.
inline Rgb InvalidDifferenceColor() { return Rgb::Constant(0.45); }
// Pixels whose difference is not finite (NaN or infinite in fit or photo).
inline Rgb NonFiniteDifferenceColor() { return Rgb::Zero(); }

// The picture itself: 3 W u + 2 separators wide, H u high, three channels of display values.
// `photo` is linear with at least 3 channels (the first three are used), `fit` row-major at the
// photo's resolution, `mask` empty (every pixel valid) or the photo's size (valid where the first
// channel is nonzero). Panels of 96 pixels and wider are labelled "photo", "fit" and
// "difference" in their top-left corner (DejaVu Sans); narrower ones are left as they are.
// Assembled with OpenImageIO's ImageBufAlgo. Returns false with *error on inconsistent sizes
// and when a label cannot be drawn (font missing).
bool RenderSideBySide(const Image& photo, const std::vector<Rgb>& fit, const Image& mask,
                      const SideBySideOptions& options, Image* picture, std::string* error);

// RenderSideBySide written to an 8-bit PNG (atomically). Errors name `path`.
bool WriteSideBySide(const std::string& path, const Image& photo, const std::vector<Rgb>& fit,
                     const Image& mask, const SideBySideOptions& options, std::string* error);
bool WriteSideBySide(const std::string& path, const Image& photo, const std::vector<Rgb>& fit,
                     const Image& mask, int upscale, std::string* error);

// Nearest-rank q-quantile (q in [0, 1]) of the finite entries; 0 when there are none.
double Percentile(std::vector<double> values, double q);

}  // namespace ivory

#endif  // IVORY_SOLVER_SIDE_BY_SIDE_H_
