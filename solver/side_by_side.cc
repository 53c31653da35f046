#include "solver/side_by_side.h"

#include <algorithm>
#include <cmath>

namespace ivory {
namespace {

const Rgb kWhite = Rgb::Constant(1.0);
// The ends of the diverging map (display values), a ColorBrewer RdBu-like red and blue.
const Rgb kRed(0.70, 0.09, 0.17);
const Rgb kBlue(0.13, 0.40, 0.67);
const Rgb kSeparator = Rgb::Constant(0.1);

bool Valid(const Image& mask, int x, int y) {
  return mask.pixels.empty() || mask.at(x, y, 0) != 0.f;
}

Rgb Display(const Rgb& linear, double exposure) {
  Rgb out;
  for (int c = 0; c < 3; ++c) {
    const double v = linear[c] * exposure;
    out[c] = std::isfinite(v) ? LinearToSrgb(static_cast<float>(std::clamp(v, 0.0, 1.0))) : 0.0;
  }
  return out;
}

Rgb PhotoPixel(const Image& photo, int x, int y) {
  return Rgb(photo.at(x, y, 0), photo.at(x, y, 1), photo.at(x, y, 2));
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

  const int panel_w = w * u;
  Image out(3 * panel_w + 2 * kSideBySideSeparator, h * u, 3);
  auto put = [&out](int x, int y, const Rgb& c) {
    for (int k = 0; k < 3; ++k) out.at(x, y, k) = static_cast<float>(c[k]);
  };
  for (int y = 0; y < out.height; ++y) {
    for (int s = 1; s <= 2; ++s) {
      for (int x = 0; x < kSideBySideSeparator; ++x) {
        put(s * panel_w + (s - 1) * kSideBySideSeparator + x, y, kSeparator);
      }
    }
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      const Rgb shown_photo = Display(PhotoPixel(photo, x, y), exposure);
      const Rgb shown_fit = Display(fit[i], exposure);
      Rgb shown_diff;
      if (!Valid(mask, x, y)) {
        shown_diff = InvalidDifferenceColor();
      } else if (!std::isfinite(diff[i])) {
        shown_diff = NonFiniteDifferenceColor();
      } else {
        // A zero scale means photo and fit agree on every valid pixel: all white.
        shown_diff = DifferenceColor(scale > 0 ? diff[i] / scale : 0.0);
      }
      for (int dy = 0; dy < u; ++dy) {
        for (int dx = 0; dx < u; ++dx) {
          const int px = x * u + dx, py = y * u + dy;
          put(px, py, shown_photo);
          put(panel_w + kSideBySideSeparator + px, py, shown_fit);
          put(2 * (panel_w + kSideBySideSeparator) + px, py, shown_diff);
        }
      }
    }
  }
  *picture = std::move(out);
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
