// ivory_real_capture: an ivory_synth capture written out as a real rig gives it (8-bit sRGB
// photos with an exposure and white-balance error, a black frame, a colour chart, OpenCV
// calibration files; prepare/real_capture_writer.h), and the comparison of the photos that
// ivory_prepare makes of them with the synthetic originals (scripts/real_capture_demo.sh).
#include <gflags/gflags.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "prepare/real_capture_writer.h"

DEFINE_string(synth, "", "The ivory_synth scene.json (photos rendered) to write out as real.");
DEFINE_string(out, "", "--synth: the output folder.");
DEFINE_double(exposure, 0.8, "The exposure error, a multiplier of the linear signal.");
DEFINE_string(white_balance, "1.12,1,0.86", "The white-balance error, r,g,b gains.");
DEFINE_int32(black_level, 3, "The dark level added to every photo, 8-bit code.");
DEFINE_string(format, "jpg", "--synth: jpg (quality 100, 4:4:4) or png.");
DEFINE_string(compare_synth, "", "Compare: the synthetic scene.json (its photos the truth).");
DEFINE_string(compare_prepared, "",
              "Compare: the assembled scene.json of the prepared photos; prints the relative "
              "RMS per photo and overall over the pixels valid in both, and the floor the 8-bit "
              "codes of --exposure, --white_balance, --black_level set.");

namespace ivory {
namespace {

int Fail(const std::string& message, int code = 2) {
  std::fprintf(stderr, "ivory_real_capture: %s\n", message.c_str());
  return code;
}

int Main() {
  std::string error;
  RealCaptureOptions o;
  o.exposure = FLAGS_exposure;
  o.black_level_code = FLAGS_black_level;
  o.format = FLAGS_format;
  std::stringstream ss(FLAGS_white_balance);
  std::string item;
  int n = 0;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double g = std::strtod(item.c_str(), &end);
    if (n >= 3 || item.empty() || *end != '\0' || !std::isfinite(g)) n = 4;
    if (n < 3) o.white_balance[n] = g;
    ++n;
  }
  if (n != 3) return Fail("--white_balance=" + FLAGS_white_balance + ": expected r,g,b");
  if (!FLAGS_compare_synth.empty() || !FLAGS_compare_prepared.empty()) {
    if (FLAGS_compare_synth.empty() || FLAGS_compare_prepared.empty()) {
      return Fail("give both --compare_synth and --compare_prepared");
    }
    std::vector<PhotoAgreement> per_photo;
    double overall = 0, floor = 0;
    if (!ComparePreparedPhotos(FLAGS_compare_synth, FLAGS_compare_prepared, &o, &per_photo,
                               &overall, &floor, &error)) {
      return Fail(error);
    }
    double worst = 0;
    for (const PhotoAgreement& a : per_photo) {
      std::printf("%s:%s relative RMS %.5f (8-bit floor %.5f) over %ld valid pixels\n",
                  a.camera.c_str(), a.light.c_str(), a.relative_rms, a.quantisation_floor,
                  a.valid_pixels);
      worst = std::max(worst, a.relative_rms);
    }
    std::printf(
        "prepared vs synthetic photos: relative RMS %.5f overall (the 8-bit codes alone, "
        "exact inverse, no JPEG: %.5f), %.5f worst of %zu\n",
        overall, floor, worst, per_photo.size());
    return 0;
  }
  if (FLAGS_synth.empty() || FLAGS_out.empty()) {
    return Fail("give --synth=SCENE --out=DIR, or --compare_synth and --compare_prepared");
  }
  RealCaptureReport report;
  if (!WriteRealCapture(FLAGS_synth, FLAGS_out, o, &report, &error)) {
    return Fail(error, error.find("cannot write") != std::string::npos ? 1 : 2);
  }
  std::fprintf(stderr,
               "ivory_real_capture: %d photos (%s, exposure %.4g, white balance %s, black level "
               "code %d = %.6g linear; %d clipped values), black frame, colour chart, %zu OpenCV "
               "calibrations, lights, masks, teeth and truth -> %s\n",
               report.photos, o.format.c_str(), o.exposure, FLAGS_white_balance.c_str(),
               o.black_level_code, report.black_level, report.clipped_values,
               report.calibration_files.size(), FLAGS_out.c_str());
  return 0;
}

}  // namespace
}  // namespace ivory

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "ivory_real_capture --synth=SYNTH/scene.json --out=DIR [--exposure=0.8] "
      "[--white_balance=1.12,1,0.86] [--black_level=3] [--format=jpg|png]; or "
      "ivory_real_capture --compare_synth=SYNTH/scene.json --compare_prepared=DIR/scene.json");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  return ivory::Main();
}
