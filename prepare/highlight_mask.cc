#include "prepare/highlight_mask.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <vector>

namespace ivory {
namespace {

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  const size_t k = std::min(values.size() - 1, static_cast<size_t>(q * (values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

bool MaskValid(const Image* mask, int x, int y) { return !mask || mask->at(x, y, 0) != 0.f; }

Eigen::Vector3d Pixel(const Image& rgb, int x, int y) {
  return Eigen::Vector3d(rgb.at(x, y, 0), rgb.at(x, y, 1), rgb.at(x, y, 2));
}

// The grey-scale opening of `values` (w x h, row-major) over the valid pixels: erosion (minimum)
// then dilation (maximum) over a (2 radius + 1)^2 square, with OpenImageIO's erode and dilate.
// Pixels outside the mask, and a border of `radius` around the image, hold +FLT_MAX for the
// erosion and -FLT_MAX for the dilation, so they never enter a valid pixel's window: the
// background cannot pull the tooth's estimate down at the silhouette. The opening removes bright
// features narrower than the window and keeps smooth shading (it never exceeds the values, and
// on a slope it follows them). Invalid pixels get 0.
std::vector<double> MaskedOpening(const std::vector<double>& values, const std::vector<char>& valid,
                                  int w, int h, int radius) {
  namespace IBA = OIIO::ImageBufAlgo;
  const int pw = w + 2 * radius, ph = h + 2 * radius, side = 2 * radius + 1;
  std::vector<float> padded(size_t(pw) * ph, FLT_MAX);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      if (valid[i]) padded[size_t(y + radius) * pw + x + radius] = static_cast<float>(values[i]);
    }
  }
  const OIIO::ImageSpec spec(pw, ph, 1, OIIO::TypeDesc::FLOAT);
  const OIIO::ImageBuf src(spec, padded.data());
  const OIIO::ImageBuf eroded = IBA::erode(src, side, side);
  std::vector<float> buffer(size_t(pw) * ph);
  eroded.get_pixels(eroded.roi(), OIIO::TypeDesc::FLOAT, buffer.data());
  for (size_t i = 0; i < buffer.size(); ++i) {
    if (padded[i] == FLT_MAX) buffer[i] = -FLT_MAX;
  }
  const OIIO::ImageBuf eroded_valid(spec, buffer.data());
  const OIIO::ImageBuf opened = IBA::dilate(eroded_valid, side, side);
  opened.get_pixels(opened.roi(), OIIO::TypeDesc::FLOAT, buffer.data());
  std::vector<double> out(size_t(w) * h, 0.0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      if (valid[i]) out[i] = buffer[size_t(y + radius) * pw + x + radius];
    }
  }
  return out;
}

// The median, over the valid pixels, of their chessboard distance to the nearest invalid pixel
// or to the outside of the image (a valid pixel on the edge is at 1): two chamfer passes.
double MedianDistanceToBorder(const std::vector<char>& valid, int w, int h) {
  std::vector<int> d(size_t(w) * h, 0);
  auto at = [&](int x, int y) {
    return x < 0 || y < 0 || x >= w || y >= h ? 0 : d[size_t(y) * w + x];
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!valid[size_t(y) * w + x]) continue;
      d[size_t(y) * w + x] =
          1 + std::min({at(x - 1, y), at(x - 1, y - 1), at(x, y - 1), at(x + 1, y - 1)});
    }
  }
  std::vector<double> distances;
  for (int y = h - 1; y >= 0; --y) {
    for (int x = w - 1; x >= 0; --x) {
      if (!valid[size_t(y) * w + x]) continue;
      int& v = d[size_t(y) * w + x];
      v = std::min(v,
                   1 + std::min({at(x + 1, y), at(x + 1, y + 1), at(x, y + 1), at(x - 1, y + 1)}));
      distances.push_back(v);
    }
  }
  return Percentile(distances, 0.5);
}

}  // namespace

Eigen::Matrix3d SuvRotation(const Eigen::Vector3d& light_color) {
  const Eigen::Vector3d s = light_color.normalized();
  // U: the RGB axis least aligned with s, made orthogonal to it; V completes a right-handed frame.
  int least;
  s.cwiseAbs().minCoeff(&least);
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  axis[least] = 1;
  const Eigen::Vector3d u = (axis - axis.dot(s) * s).normalized();
  const Eigen::Vector3d v = s.cross(u);
  Eigen::Matrix3d r;
  r.row(0) = s.transpose();
  r.row(1) = u.transpose();
  r.row(2) = v.transpose();
  return r;
}

bool DetectHighlights(const Image& linear_rgb, const Image* mask, const HighlightOptions& options,
                      HighlightResult* result, std::string* error) {
  if (linear_rgb.channels < 3) {
    *error = "a highlight mask needs an RGB photo; this one has " +
             std::to_string(linear_rgb.channels) + " channel(s)";
    return false;
  }
  if (mask && (mask->width != linear_rgb.width || mask->height != linear_rgb.height)) {
    *error = "the mask is " + std::to_string(mask->width) + "x" + std::to_string(mask->height) +
             " but the photo is " + std::to_string(linear_rgb.width) + "x" +
             std::to_string(linear_rgb.height);
    return false;
  }
  const Eigen::Vector3d& l = options.light_color;
  if (!(l.minCoeff() >= 0 && l.maxCoeff() > 0 && l.allFinite())) {
    *error = "light colour (" + std::to_string(l.x()) + ", " + std::to_string(l.y()) + ", " +
             std::to_string(l.z()) + "): expected non-negative RGB, not all zero";
    return false;
  }
  if (!(options.threshold > 0 && options.threshold < 1)) {
    *error = "highlight threshold " + std::to_string(options.threshold) +
             ": the specular share is in [0, 1]; give a threshold in (0, 1)";
    return false;
  }
  if (options.window_radius < 0) {
    *error = "highlight window radius " + std::to_string(options.window_radius) +
             ": the opening needs a window of at least 3x3 pixels (radius >= 1; 0: from the "
             "mask)";
    return false;
  }
  if (options.window_radius == 0 && !(options.window_scale > 0 && options.window_scale < 100)) {
    *error = "highlight window scale " + std::to_string(options.window_scale) +
             ": expected a positive factor of the mask's median distance to its border";
    return false;
  }
  const Eigen::Matrix3d suv = SuvRotation(l);
  const int w = linear_rgb.width, h = linear_rgb.height;
  std::vector<Eigen::Vector3d> suv_of(size_t(w) * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) suv_of[size_t(y) * w + x] = suv * Pixel(linear_rgb, x, y);
  }
  std::vector<double> s_of(size_t(w) * h), uv_of(size_t(w) * h);
  std::vector<double> brightness;
  HighlightResult r;
  const int radius = std::max(0, options.smoothing_radius);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      int n = 0;
      for (int yy = std::max(0, y - radius); yy <= std::min(h - 1, y + radius); ++yy) {
        for (int xx = std::max(0, x - radius); xx <= std::min(w - 1, x + radius); ++xx) {
          if (!MaskValid(mask, xx, yy)) continue;
          sum += suv_of[size_t(yy) * w + xx];
          ++n;
        }
      }
      const Eigen::Vector3d p = n > 0 ? Eigen::Vector3d(sum / n) : suv_of[size_t(y) * w + x];
      s_of[size_t(y) * w + x] = p[0];
      uv_of[size_t(y) * w + x] = std::hypot(p[1], p[2]);
      if (MaskValid(mask, x, y)) {
        ++r.valid_pixels_in;
        brightness.push_back(p[0]);
      }
    }
  }
  const double min_s = options.min_brightness * Percentile(brightness, 0.99);
  auto lit = [&](size_t i) { return s_of[i] > min_s && s_of[i] > 0; };
  double k = options.diffuse_ratio;
  if (!(k > 0)) {
    std::vector<double> ratios;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const size_t i = size_t(y) * w + x;
        if (MaskValid(mask, x, y) && lit(i) && uv_of[i] > 0) ratios.push_back(s_of[i] / uv_of[i]);
      }
    }
    k = Percentile(ratios, options.ratio_percentile);
  }
  r.diffuse_ratio = k;
  r.used_spatial = options.method != HighlightMethod::kSuv;
  r.used_suv = options.method == HighlightMethod::kSuv ||
               (options.method == HighlightMethod::kAuto && k > 0 && 1 / k >= options.min_chroma);
  // The diffuse S from space: the opening of the smoothed S (smoothing keeps the erosion's
  // minimum from following the noise down), against the pixel's own S (a one-pixel glint is not
  // averaged away).
  std::vector<char> valid_of(size_t(w) * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) valid_of[size_t(y) * w + x] = MaskValid(mask, x, y);
  }
  std::vector<double> opening;
  if (r.used_spatial) {
    r.window_radius =
        options.window_radius > 0
            ? options.window_radius
            : std::max(1, static_cast<int>(std::lround(options.window_scale *
                                                       MedianDistanceToBorder(valid_of, w, h))));
    opening = MaskedOpening(s_of, valid_of, w, h, r.window_radius);
  }
  r.highlights = Image(w, h, 1);
  r.valid = Image(w, h, 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      const bool in = MaskValid(mask, x, y);
      bool highlight = in && lit(i);
      // The share of S that the diffuse ratio cannot explain.
      if (highlight && r.used_suv)
        highlight = (s_of[i] - k * uv_of[i]) / s_of[i] > options.threshold;
      // The share of S above the local diffuse estimate.
      const double s = suv_of[i][0];
      if (highlight && r.used_spatial)
        highlight = s > 0 && (s - opening[i]) / s > options.threshold;
      r.highlights.at(x, y, 0) = highlight ? 1.f : 0.f;
      r.valid.at(x, y, 0) = in && !highlight ? 1.f : 0.f;
      r.highlight_pixels += highlight;
    }
  }
  *result = std::move(r);
  return true;
}

Image HighlightCheckImage(const Image& linear_rgb, const Image* mask,
                          const HighlightResult& result) {
  const int w = linear_rgb.width, h = linear_rgb.height;
  std::vector<double> values;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) values.push_back(Pixel(linear_rgb, x, y).maxCoeff());
  }
  const double top = Percentile(values, 0.99);
  const float scale = top > 0 ? static_cast<float>(0.9 / top) : 1.f;
  Image out(w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) {
        float v = std::clamp(linear_rgb.at(x, y, c) * scale, 0.f, 1.f);
        if (!MaskValid(mask, x, y)) v /= 3;
        if (result.highlights.at(x, y, 0) != 0.f) v = 0.5f * v + 0.5f * (c == 1 ? 0.f : 1.f);
        out.at(x, y, c) = v;
      }
    }
  }
  return out;
}

}  // namespace ivory
