#include "prepare/undistort.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ivory {

Eigen::Vector2d DistortedSource(const Camera& camera, const LensDistortion& distortion, double px,
                                double py) {
  const double x = (px - camera.cx) / camera.fx, y = (py - camera.cy) / camera.fy;
  double xd = 0, yd = 0;
  distortion.Distort(x, y, &xd, &yd);
  return Eigen::Vector2d(camera.fx * xd + camera.cx, camera.fy * yd + camera.cy);
}

double FoldRadius(const LensDistortion& distortion, double r_max) {
  const auto& c = distortion.coefficients;
  const auto profile = [&](double r) {
    const double r2 = r * r, r4 = r2 * r2, r6 = r4 * r2;
    return r * (1 + c[0] * r2 + c[1] * r4 + c[4] * r6) / (1 + c[5] * r2 + c[6] * r4 + c[7] * r6);
  };
  constexpr int kSteps = 20000;
  double previous = 0;
  for (int k = 1; k <= kSteps; ++k) {
    const double r = r_max * k / kSteps, g = profile(r);
    if (!(g > previous)) return r_max * (k - 1) / kSteps;
    previous = g;
  }
  return std::numeric_limits<double>::infinity();
}

bool UndistortPhoto(const Image& photo, const Image* mask, const CalibratedCamera& camera,
                    Image* undistorted, Image* valid, UndistortReport* report, std::string* error) {
  const Camera& c = camera.camera;
  const auto size = [](const Image& im) {
    return std::to_string(im.width) + "x" + std::to_string(im.height);
  };
  const std::string camera_size = std::to_string(c.width) + "x" + std::to_string(c.height);
  if (photo.width != c.width || photo.height != c.height) {
    *error = "photo of " + size(photo) + " pixels, camera \"" + c.name + "\" (" + camera.source +
             ") has width x height = " + camera_size;
    return false;
  }
  if (mask != nullptr && (mask->width != c.width || mask->height != c.height)) {
    *error = "mask of " + size(*mask) + " pixels, camera \"" + c.name + "\" (" + camera.source +
             ") has width x height = " + camera_size;
    return false;
  }
  const int w = c.width, h = c.height, channels = photo.channels;
  Image out(w, h, channels), ok(w, h, 1);
  UndistortReport r;
  // The farthest normalised radius of the image's corners.
  double r_max = 0;
  for (const double px : {0.0, double(w)}) {
    for (const double py : {0.0, double(h)}) {
      r_max = std::max(r_max, std::hypot((px - c.cx) / c.fx, (py - c.cy) / c.fy));
    }
  }
  r.fold_radius = FoldRadius(camera.distortion, r_max);
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      if (std::hypot((i + 0.5 - c.cx) / c.fx, (j + 0.5 - c.cy) / c.fy) >= r.fold_radius) {
        ++r.folded_pixels;
        continue;
      }
      const Eigen::Vector2d s = DistortedSource(c, camera.distortion, i + 0.5, j + 0.5);
      r.max_displacement_px =
          std::max(r.max_displacement_px, (s - Eigen::Vector2d(i + 0.5, j + 0.5)).norm());
      if (!(s.x() >= 0 && s.x() < w && s.y() >= 0 && s.y() < h)) {
        ++r.outside_pixels;
        continue;
      }
      // Bilinear between pixel centres (at +0.5); taps beyond the border clamp to it.
      const double sx = s.x() - 0.5, sy = s.y() - 0.5;
      const int x0 = static_cast<int>(std::floor(sx)), y0 = static_cast<int>(std::floor(sy));
      const double ax = sx - x0, ay = sy - y0;
      const int xs[2] = {std::clamp(x0, 0, w - 1), std::clamp(x0 + 1, 0, w - 1)};
      const int ys[2] = {std::clamp(y0, 0, h - 1), std::clamp(y0 + 1, 0, h - 1)};
      const double wx[2] = {1 - ax, ax}, wy[2] = {1 - ay, ay};
      bool masked = false;
      if (mask != nullptr) {
        for (int b = 0; b < 2; ++b) {
          for (int a = 0; a < 2; ++a) {
            if (wx[a] * wy[b] > 0 && mask->at(xs[a], ys[b], 0) == 0) masked = true;
          }
        }
      }
      if (masked) {
        ++r.masked_pixels;
        continue;
      }
      for (int ch = 0; ch < channels; ++ch) {
        double v = 0;
        for (int b = 0; b < 2; ++b) {
          for (int a = 0; a < 2; ++a) v += wx[a] * wy[b] * photo.at(xs[a], ys[b], ch);
        }
        out.at(i, j, ch) = static_cast<float>(v);
      }
      ok.at(i, j, 0) = 1.f;
      ++r.valid_pixels;
    }
  }
  *undistorted = std::move(out);
  *valid = std::move(ok);
  *report = r;
  return true;
}

}  // namespace ivory
