// image_compare: two linear images of the same size (EXR) against each other and, optionally,
// against a reference: per-channel means, the ratio of means, and RMSE over pixel-channels.
//   image_compare A.exr B.exr [MASK]     # mean(A) / mean(B), RMSE(A - B), relative RMSE
// With MASK (any image, valid where its first channel is nonzero), over its valid pixels only.
// One line, key=value, for bench/cycles_compare.sh.
#include <cmath>
#include <cstdio>
#include <string>

#include "data/image.h"

int main(int argc, char** argv) {
  if (argc != 3 && argc != 4) {
    std::fprintf(stderr, "usage: image_compare A.exr B.exr [MASK]\n");
    return 2;
  }
  ivory::Image a, b;
  std::string error;
  if (!ivory::ReadImage(argv[1], &a, &error) || !ivory::ReadImage(argv[2], &b, &error)) {
    std::fprintf(stderr, "image_compare: %s\n", error.c_str());
    return 2;
  }
  if (a.width != b.width || a.height != b.height || a.channels < 3 || b.channels < 3) {
    std::fprintf(stderr, "image_compare: %s is %dx%dx%d, %s is %dx%dx%d\n", argv[1], a.width,
                 a.height, a.channels, argv[2], b.width, b.height, b.channels);
    return 2;
  }
  ivory::Image mask;
  if (argc == 4 && (!ivory::ReadImageRaw(argv[3], &mask, &error) || mask.width != a.width ||
                    mask.height != a.height)) {
    std::fprintf(stderr, "image_compare: mask %s: %s\n", argv[3],
                 error.empty() ? "not the images' size" : error.c_str());
    return 2;
  }
  double sum_a[3] = {0, 0, 0}, sum_b[3] = {0, 0, 0}, ss = 0, sb2 = 0;
  int n = 0;
  for (int i = 0; i < a.width * a.height; ++i) {
    if (!mask.pixels.empty() && mask.pixels[size_t(i) * mask.channels] == 0) continue;
    ++n;
    for (int c = 0; c < 3; ++c) {
      const double x = a.pixels[size_t(i) * a.channels + c];
      const double y = b.pixels[size_t(i) * b.channels + c];
      sum_a[c] += x;
      sum_b[c] += y;
      ss += (x - y) * (x - y);
      sb2 += y * y;
    }
  }
  const double mean_a = (sum_a[0] + sum_a[1] + sum_a[2]) / (3.0 * n);
  const double mean_b = (sum_b[0] + sum_b[1] + sum_b[2]) / (3.0 * n);
  std::printf(
      "mean_a=%.6g mean_b=%.6g ratio=%.5f ratio_r=%.5f ratio_g=%.5f ratio_b=%.5f rmse=%.6g "
      "relative_rmse=%.6g\n",
      mean_a, mean_b, mean_a / mean_b, sum_a[0] / sum_b[0], sum_a[1] / sum_b[1],
      sum_a[2] / sum_b[2], std::sqrt(ss / (3.0 * n)), std::sqrt(ss / sb2));
  return 0;
}
