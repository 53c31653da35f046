#include "data/downsample.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <cassert>
#include <utility>

namespace ivory {

Image BoxDownsample(const Image& image, int k) {
  assert(k >= 1 && image.width >= k && image.height >= k);
  namespace IBA = OIIO::ImageBufAlgo;
  const int w = image.width / k, h = image.height / k;
  // Read-only view of the pixels (OpenImageIO takes a non-const pointer for any buffer it wraps).
  const OIIO::ImageBuf src(
      OIIO::ImageSpec(image.width, image.height, image.channels, OIIO::TypeDesc::FLOAT),
      const_cast<float*>(image.pixels.data()));
  const OIIO::ImageBuf kept = IBA::cut(src, OIIO::ROI(0, w * k, 0, h * k, 0, 1, 0, image.channels));
  // A box one output pixel wide covers exactly the K x K source pixels of that output pixel (the
  // source pixel centres lie strictly inside it), each with weight 1/K². OpenImageIO sums in
  // float: off the exact mean by at most 1e-6 times the block's largest value (3e-7 measured
  // for K = 2..8).
  OIIO::ImageBuf out(OIIO::ImageSpec(w, h, image.channels, OIIO::TypeDesc::FLOAT));
  IBA::resize(out, kept, "box", 1.0f);
  Image result(w, h, image.channels);
  out.get_pixels(out.roi(), OIIO::TypeDesc::FLOAT, result.pixels.data());
  return result;
}

Image ConservativeMaskDownsample(const Image& mask, int k) {
  assert(k >= 1 && mask.width >= k && mask.height >= k && mask.channels >= 1);
  Image out(mask.width / k, mask.height / k, 1);
  for (int y = 0; y < out.height; ++y) {
    for (int x = 0; x < out.width; ++x) {
      bool valid = true;
      for (int sy = y * k; valid && sy < (y + 1) * k; ++sy) {
        for (int sx = x * k; valid && sx < (x + 1) * k; ++sx) {
          // "Nonzero" as the scene format defines validity (NaN counts as nonzero there too).
          valid = mask.at(sx, sy, 0) != 0.f;
        }
      }
      out.at(x, y, 0) = valid ? 1.f : 0.f;
    }
  }
  return out;
}

bool DownsampleScene(const Scene& in, int k, Scene* out, std::string* error) {
  if (k < 1) {
    *error = "downsample factor must be >= 1, got " + std::to_string(k);
    return false;
  }
  for (size_t i = 0; i < in.cameras.size(); ++i) {
    const Camera& c = in.cameras[i];
    if (c.width / k < 1 || c.height / k < 1) {
      *error = "cameras[" + std::to_string(i) + "] (\"" + c.name + "\", " +
               std::to_string(c.width) + "x" + std::to_string(c.height) +
               ") has no pixels left at 1/" + std::to_string(k) + " resolution";
      return false;
    }
  }
  // Check the photos against their cameras before writing anything.
  for (size_t i = 0; i < in.images.size(); ++i) {
    const Photo& p = in.images[i];
    const bool has_pixels = !p.image.pixels.empty() || !p.mask.pixels.empty();
    if (!has_pixels) continue;
    int ci = p.camera_index;
    if (ci < 0 || ci >= static_cast<int>(in.cameras.size())) ci = in.FindCamera(p.camera);
    const std::string where =
        "images[" + std::to_string(i) + "] (" + p.camera + ":" + p.light + ")";
    if (ci < 0) {
      *error = where + ": unknown camera \"" + p.camera + "\"";
      return false;
    }
    const Camera& c = in.cameras[ci];
    auto check = [&](const Image& img, const char* what) {
      if (img.pixels.empty()) return true;
      if (img.width != c.width || img.height != c.height || img.channels < 1 ||
          img.pixels.size() != size_t(img.width) * img.height * img.channels) {
        *error = where + ": " + what + " is " + std::to_string(img.width) + "x" +
                 std::to_string(img.height) + "x" + std::to_string(img.channels) + ", camera \"" +
                 c.name + "\" is " + std::to_string(c.width) + "x" + std::to_string(c.height);
        return false;
      }
      return true;
    };
    if (!check(p.image, "photo") || !check(p.mask, "mask")) return false;
  }

  Scene result = in;
  if (k == 1) {
    *out = std::move(result);
    return true;
  }
  for (Camera& c : result.cameras) {
    c.width /= k;
    c.height /= k;
    c.fx /= k;
    c.fy /= k;
    c.cx /= k;
    c.cy /= k;
  }
  for (size_t i = 0; i < result.images.size(); ++i) {
    Photo& p = result.images[i];
    if (!p.image.pixels.empty()) p.image = BoxDownsample(in.images[i].image, k);
    if (!p.mask.pixels.empty()) p.mask = ConservativeMaskDownsample(in.images[i].mask, k);
  }
  *out = std::move(result);
  return true;
}

}  // namespace ivory
