// ivory_image_agreement: do two renderers render the same expected image? Each gives K
// independent renders (EXR, same size); per pixel-channel, the means' difference over its
// standard error (from the K renders' sample variances) is z. Passes when the images' sums
// agree within --sum_tolerance (relative) and within 4 standard errors of the sum, and no more
// than --max_outside of the pixel-channels have |z| > 3 (with K = 8 the Student-t tails put
// about 1 % there when both are the same image). Used by tests/blender_render_test.sh.
//   ivory_image_agreement --a=a1.exr,a2.exr,... --b=b1.exr,b2.exr,...
#include <gflags/gflags.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "data/image.h"

DEFINE_string(a, "", "Comma-separated renders of the first renderer (independent seeds).");
DEFINE_string(b, "", "Comma-separated renders of the second renderer.");
DEFINE_double(sum_tolerance, 0.02, "Largest relative difference of the image sums.");
DEFINE_double(max_outside, 0.03, "Largest fraction of pixel-channels with |z| > 3.");

namespace ivory {
namespace {

struct Stack {
  int width = 0, height = 0, k = 0;
  std::vector<double> mean, variance_of_mean;  // per pixel-channel (RGB)
  std::vector<double> sums;                    // each render's sum
};

bool Load(const std::string& list, Stack* s, std::string* error) {
  std::stringstream ss(list);
  std::string path;
  std::vector<Image> images;
  while (std::getline(ss, path, ',')) {
    Image im;
    if (!ReadImage(path, &im, error)) return false;
    if (im.channels < 3 || (!images.empty() && (im.width != images[0].width ||
                                                im.height != images[0].height))) {
      *error = path + ": not an RGB image of the others' size";
      return false;
    }
    images.push_back(im);
  }
  if (images.size() < 2) {
    *error = "'" + list + "': at least two renders are needed for a variance";
    return false;
  }
  s->width = images[0].width;
  s->height = images[0].height;
  s->k = static_cast<int>(images.size());
  const size_t n = size_t(s->width) * s->height * 3;
  s->mean.assign(n, 0);
  s->variance_of_mean.assign(n, 0);
  for (const Image& im : images) {
    double sum = 0;
    for (size_t i = 0; i < n; ++i) {
      const double v = im.pixels[(i / 3) * im.channels + i % 3];
      s->mean[i] += v / s->k;
      sum += v;
    }
    s->sums.push_back(sum);
  }
  for (const Image& im : images) {
    for (size_t i = 0; i < n; ++i) {
      const double d = im.pixels[(i / 3) * im.channels + i % 3] - s->mean[i];
      s->variance_of_mean[i] += d * d / (s->k - 1) / s->k;
    }
  }
  return true;
}

void SumAndError(const Stack& s, double* mean, double* se) {
  *mean = 0;
  for (double v : s.sums) *mean += v / s.k;
  double ss = 0;
  for (double v : s.sums) ss += (v - *mean) * (v - *mean);
  *se = std::sqrt(ss / (s.k - 1) / s.k);
}

int Run() {
  Stack a, b;
  std::string error;
  if (!Load(FLAGS_a, &a, &error) || !Load(FLAGS_b, &b, &error)) {
    std::fprintf(stderr, "ivory_image_agreement: %s\n", error.c_str());
    return 2;
  }
  if (a.width != b.width || a.height != b.height) {
    std::fprintf(stderr, "ivory_image_agreement: %dx%d against %dx%d\n", a.width, a.height,
                 b.width, b.height);
    return 2;
  }
  double sa, ea, sb, eb;
  SumAndError(a, &sa, &ea);
  SumAndError(b, &sb, &eb);
  const double sum_z = (sa - sb) / std::hypot(ea, eb);
  int outside = 0, counted = 0;
  double z2 = 0;
  for (size_t i = 0; i < a.mean.size(); ++i) {
    const double v = a.variance_of_mean[i] + b.variance_of_mean[i];
    if (v <= 0) {
      if (a.mean[i] != b.mean[i]) ++outside;  // noise-free and different
      ++counted;
      continue;
    }
    const double z = (a.mean[i] - b.mean[i]) / std::sqrt(v);
    z2 += z * z;
    if (std::abs(z) > 3) ++outside;
    ++counted;
  }
  const double fraction = double(outside) / counted;
  const bool sums_ok = std::abs(sa / sb - 1) <= FLAGS_sum_tolerance && std::abs(sum_z) < 4;
  const bool pixels_ok = fraction <= FLAGS_max_outside;
  std::printf(
      "sums: a/b = %.5f (a %.6g ± %.2g, b %.6g ± %.2g, z %+.2f)%s\n"
      "pixel-channels: %d, |z| > 3 in %d (%.2f %%, allowed %.2f %%), mean z² %.3f%s\n",
      sa / sb, sa, ea, sb, eb, sum_z, sums_ok ? "" : "  <- FAIL", counted, outside,
      100 * fraction, 100 * FLAGS_max_outside, z2 / counted, pixels_ok ? "" : "  <- FAIL");
  return sums_ok && pixels_ok ? 0 : 1;
}

}  // namespace
}  // namespace ivory

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "Compares two renderers' expected images from independent renders of each.\n"
      "  ivory_image_agreement --a=a1.exr,a2.exr,... --b=b1.exr,b2.exr,...");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  return ivory::Run();
}
