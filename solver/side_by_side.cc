#include "solver/side_by_side.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <cmath>

namespace ivory {
namespace {

namespace IBA = OIIO::ImageBufAlgo;

const Rgb kWhite = Rgb::Constant(1.0);
// The ends of the diverging map (display values), a ColorBrewer RdBu-like red and blue.
const Rgb kRed(0.70, 0.09, 0.17);
const Rgb kBlue(0.13, 0.40, 0.67);
const float kSeparator[3] = {0.1f, 0.1f, 0.1f};
// Narrower panels are left unlabelled: a legible label would hide much of the picture.
constexpr int kMinLabelledPanelWidth = 96;
// fonts-dejavu-core (scripts/install-deps.sh); OpenImageIO looks it up among the system fonts.
constexpr const char* kLabelFont = "DejaVuSans";

bool Valid(const Image& mask, int x, int y) {
  return mask.pixels.empty() || mask.at(x, y, 0) != 0.f;
}

Rgb PhotoPixel(const Image& photo, int x, int y) {
  return Rgb(photo.at(x, y, 0), photo.at(x, y, 1), photo.at(x, y, 2));
}

// A w x h RGB float image of pixel(x, y).
template <typename PixelFn>
OIIO::ImageBuf RgbBuffer(int w, int h, PixelFn pixel) {
  std::vector<float> values(size_t(w) * h * 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const Rgb c = pixel(x, y);
      for (int k = 0; k < 3; ++k) values[(size_t(y) * w + x) * 3 + k] = static_cast<float>(c[k]);
    }
  }
  OIIO::ImageBuf buf(OIIO::ImageSpec(w, h, 3, OIIO::TypeDesc::FLOAT));
  buf.set_pixels(buf.roi(), OIIO::TypeDesc::FLOAT, values.data());
  return buf;
}

// Each pixel becomes a u x u block (nearest neighbour).
OIIO::ImageBuf Upscale(const OIIO::ImageBuf& src, int u) {
  const OIIO::ImageSpec& s = src.spec();
  OIIO::ImageBuf up(OIIO::ImageSpec(s.width * u, s.height * u, s.nchannels, OIIO::TypeDesc::FLOAT));
  IBA::resample(up, src, /*interpolate=*/false);
  return up;
}

// Linear RGB to display values: times `exposure`, non-finite values black, clamped to [0, 1],
// sRGB-encoded. OpenImageIO's built-in sRGB curve (no OCIO config needed) is within 1e-5 of
// LinearToSrgb, well inside an 8-bit step.
OIIO::ImageBuf Display(const OIIO::ImageBuf& linear, double exposure) {
  OIIO::ImageBuf exposed = IBA::mul(linear, static_cast<float>(exposure));
  IBA::fixNonFinite(exposed, exposed, IBA::NONFINITE_BLACK);
  return IBA::colorconvert(IBA::clamp(exposed, 0.f, 1.f), "linear", "sRGB", /*unpremult=*/false);
}

}  // namespace

double Percentile(std::vector<double> values, double q) {
  values.erase(
      std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }),
      values.end());
  if (values.empty()) return 0.0;
  // Nearest rank: the smallest value with at least a fraction q of the values <= it.
  const double rank = std::ceil(std::clamp(q, 0.0, 1.0) * values.size());
  const size_t index = static_cast<size_t>(std::max(rank, 1.0)) - 1;
  std::nth_element(values.begin(), values.begin() + index, values.end());
  return values[index];
}

Rgb DifferenceColor(double t) {
  if (!std::isfinite(t)) return NonFiniteDifferenceColor();
  t = std::clamp(t, -1.0, 1.0);
  return t >= 0 ? kWhite + t * (kRed - kWhite) : kWhite + (-t) * (kBlue - kWhite);
}

bool RenderSideBySide(const Image& photo, const std::vector<Rgb>& fit, const Image& mask,
                      const SideBySideOptions& options, Image* picture, std::string* error) {
  const int w = photo.width, h = photo.height;
  if (w <= 0 || h <= 0 || photo.channels < 3 ||
      photo.pixels.size() != size_t(w) * h * photo.channels) {
    *error = "photo is " + std::to_string(w) + "x" + std::to_string(h) + "x" +
             std::to_string(photo.channels) + " (need an RGB image)";
    return false;
  }
  if (fit.size() != size_t(w) * h) {
    *error = "fit has " + std::to_string(fit.size()) + " pixels, the photo " +
             std::to_string(size_t(w) * h) + " (" + std::to_string(w) + "x" + std::to_string(h) +
             ")";
    return false;
  }
  if (!mask.pixels.empty() && (mask.width != w || mask.height != h || mask.channels < 1)) {
    *error = "mask is " + std::to_string(mask.width) + "x" + std::to_string(mask.height) +
             ", the photo " + std::to_string(w) + "x" + std::to_string(h);
    return false;
  }
  const int u = options.upscale;
  if (u < 1 || size_t(3) * w * u > (size_t(1) << 16) || size_t(h) * u > (size_t(1) << 16)) {
    *error = "upscale " + std::to_string(u) + " is not in [1, 65536 / image size]";
    return false;
  }

  // Exposure and difference scale from the valid pixels.
  std::vector<double> brightness, abs_diff;
  std::vector<double> diff(size_t(w) * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const Rgb p = PhotoPixel(photo, x, y);
      const size_t i = size_t(y) * w + x;
      diff[i] = (fit[i] - p).mean();
      if (!Valid(mask, x, y)) continue;
      brightness.push_back(p.maxCoeff());
      abs_diff.push_back(std::abs(diff[i]));
    }
  }
  double exposure = options.exposure;
  if (!(exposure > 0)) {
    const double p99 = Percentile(brightness, 0.99);
    exposure = p99 > 0 ? 1.0 / p99 : 1.0;
  }
  double scale = options.difference_scale;
  if (!(scale > 0)) scale = Percentile(abs_diff, 0.99);

  const OIIO::ImageBuf shown_photo =
      Display(RgbBuffer(w, h, [&](int x, int y) { return PhotoPixel(photo, x, y); }), exposure);
  const OIIO::ImageBuf shown_fit =
      Display(RgbBuffer(w, h, [&](int x, int y) { return fit[size_t(y) * w + x]; }), exposure);
  for (const OIIO::ImageBuf* shown : {&shown_photo, &shown_fit}) {
    if (shown->has_error() || !shown->initialized()) {
      *error = "cannot sRGB-encode the picture: " + shown->geterror();
      return false;
    }
  }
  const OIIO::ImageBuf shown_diff = RgbBuffer(w, h, [&](int x, int y) {
    const double d = diff[size_t(y) * w + x];
    if (!Valid(mask, x, y)) return InvalidDifferenceColor();
    if (!std::isfinite(d)) return NonFiniteDifferenceColor();
    // A zero scale means photo and fit agree on every valid pixel: all white.
    return DifferenceColor(scale > 0 ? d / scale : 0.0);
  });

  const int panel_w = w * u;
  OIIO::ImageBuf out(
      OIIO::ImageSpec(3 * panel_w + 2 * kSideBySideSeparator, h * u, 3, OIIO::TypeDesc::FLOAT));
  IBA::fill(out, kSeparator);
  const OIIO::ImageBuf* panels[3] = {&shown_photo, &shown_fit, &shown_diff};
  const char* labels[3] = {"photo", "fit", "difference"};
  for (int p = 0; p < 3; ++p) {
    const int x0 = p * (panel_w + kSideBySideSeparator);
    if (!IBA::paste(out, x0, 0, 0, 0, Upscale(*panels[p], u))) {
      *error = "cannot assemble the picture: " + out.geterror();
      return false;
    }
    if (panel_w < kMinLabelledPanelWidth) continue;
    // White with a dark outline, legible on photo, fit and the white difference alike.
    const int size = std::clamp(panel_w / 12, 12, 28);
    const float white[3] = {1.f, 1.f, 1.f};
    if (!IBA::render_text(out, x0 + size / 2, size / 2, labels[p], size, kLabelFont, white,
                          IBA::TextAlignX::Left, IBA::TextAlignY::Top, /*shadow=*/1)) {
      *error =
          std::string("cannot label the picture with font ") + kLabelFont + ": " + out.geterror();
      return false;
    }
  }
  Image result(out.spec().width, out.spec().height, 3);
  out.get_pixels(out.roi(), OIIO::TypeDesc::FLOAT, result.pixels.data());
  *picture = std::move(result);
  return true;
}

bool WriteSideBySide(const std::string& path, const Image& photo, const std::vector<Rgb>& fit,
                     const Image& mask, const SideBySideOptions& options, std::string* error) {
  Image picture;
  if (!RenderSideBySide(photo, fit, mask, options, &picture, error)) {
    *error = "cannot write " + path + ": " + *error;
    return false;
  }
  // Display values already: written as they are.
  return WriteMaskPng(path, picture, error);
}

bool WriteSideBySide(const std::string& path, const Image& photo, const std::vector<Rgb>& fit,
                     const Image& mask, int upscale, std::string* error) {
  SideBySideOptions options;
  options.upscale = upscale;
  return WriteSideBySide(path, photo, fit, mask, options, error);
}

}  // namespace ivory
