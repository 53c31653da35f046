// ivory_synth: writes a complete synthetic capture (scene-format.md, "The programs"): meshes,
// masks, scene.json (literature starting point), truth.json (ground truth) and the photos
// rendered from the truth. World frame and truth perturbation: data/synthetic_capture.h.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "data/file_util.h"
#include "data/image.h"
#include "data/synthetic_capture.h"
#include "render/progress_bar.h"
#include "render/renderer.h"

DEFINE_string(out, "",
              "Output folder (created): scene.json, truth.json, meshes/, masks/, photos/.");
DEFINE_int32(teeth, 1, "1: one maxillary central incisor before a grey backdrop; 14: upper jaw.");
DEFINE_int32(cameras, 3, "Cameras: 1 (center), 2 (+left), 3 (+right).");
DEFINE_int32(lights, 54, "Point lights on the frontal hemisphere, 1 m away.");
DEFINE_bool(full_sphere_lights, false,
            "Lights on the whole sphere instead (transillumination; consecutive lights "
            "alternate between the hemispheres).");
DEFINE_bool(backdrop, true,
            "--teeth=1: the grey backdrop behind the tooth (turn it off with "
            "--full_sphere_lights, or it shadows the lights behind).");
DEFINE_int32(width, 128, "Image width, pixels.");
DEFINE_int32(height, 96, "Image height, pixels.");
DEFINE_int32(spp, 64, "Samples per pixel of the photos (also the scenes' render.spp).");
DEFINE_uint64(seed, 1, "Seed of the truth perturbation, the renders and the noise.");
DEFINE_int32(max_depth, 64, "Scattering vertices per path.");
DEFINE_int32(threads, 0, "Render threads (0: every core). Photos do not depend on it.");
DEFINE_bool(photos, true, "Render the photos (false: geometry, masks and JSON only).");
DEFINE_bool(noise, false, "Add Poisson-Gaussian sensor noise to the photos.");
DEFINE_double(noise_gain, 1000.0, "Photo-electrons per unit of linear pixel value (--noise).");
DEFINE_double(noise_read, 0.002, "Read-noise standard deviation, linear units (--noise).");
DEFINE_int32(tooth_rings, 48, "Rings per tooth surface (axial mesh resolution).");
DEFINE_int32(tooth_segments, 48, "Vertices per ring (even).");
DEFINE_double(camera_distance, 280.0, "Camera distance from the teeth, mm.");
DEFINE_double(side_angle, 27.5, "Azimuth of the left/right cameras, degrees.");
DEFINE_double(light_distance, 1000.0, "Light distance from the teeth, mm.");
DEFINE_double(start_offset, 0.0,
              "Move scene.json's enamel and dentin away from the literature start: sigma_t and "
              "1 - albedo times 1 + F (the truth does not change). In (-1, 1].");
DEFINE_double(light_intensity, 0.0,
              "Radiant intensity per channel (0: ~0.4 linear radiance on a lit tooth).");

namespace ivory {
namespace {

int Fail(const std::string& message) {
  std::fprintf(stderr, "ivory_synth: %s\n", message.c_str());
  return 2;
}

int Main() {
  if (FLAGS_out.empty()) return Fail("--out is required");
  SyntheticCaptureOptions o;
  o.teeth = FLAGS_teeth;
  o.cameras = FLAGS_cameras;
  o.lights = FLAGS_lights;
  o.full_sphere_lights = FLAGS_full_sphere_lights;
  o.backdrop = FLAGS_backdrop;
  o.width = FLAGS_width;
  o.height = FLAGS_height;
  o.spp = FLAGS_spp;
  o.seed = FLAGS_seed;
  o.max_depth = FLAGS_max_depth;
  o.tooth_rings = FLAGS_tooth_rings;
  o.tooth_segments = FLAGS_tooth_segments;
  o.camera_distance = FLAGS_camera_distance;
  o.camera_side_angle_deg = FLAGS_side_angle;
  o.light_distance = FLAGS_light_distance;
  o.light_intensity = FLAGS_light_intensity;
  o.start_offset = FLAGS_start_offset;
  if (FLAGS_noise && !(FLAGS_noise_gain > 0 && FLAGS_noise_read >= 0)) {
    return Fail("--noise_gain must be > 0 and --noise_read >= 0");
  }

  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  Scene capture, truth;
  std::string error;
  if (!BuildSyntheticCapture(o, &capture, &truth, &error)) return Fail(error);
  std::unique_ptr<Renderer> renderer;
  if (FLAGS_photos) {
    // Before writing anything: a scene the renderer refuses leaves no partial capture.
    renderer = Renderer::Create(truth, &error);
    if (!renderer) return Fail("cannot render the truth: " + error);
  }
  if (!WriteSyntheticCapture(FLAGS_out, capture, truth, &error)) return Fail(error);
  std::fprintf(stderr,
               "ivory_synth: wrote the geometry, masks, scene.json and truth.json to %s "
               "(%.1f s)\n",
               FLAGS_out.c_str(), elapsed());
  if (!FLAGS_photos) return 0;

  const size_t total = truth.images.size();
  ProgressBar bar("ivory_synth: photos", static_cast<long>(total));
  for (size_t i = 0; i < total; ++i) {
    const Photo& photo = truth.images[i];
    RenderOptions ro;
    ro.spp = FLAGS_spp;
    ro.max_depth = FLAGS_max_depth;
    ro.seed = PhotoRenderSeed(FLAGS_seed, i);
    ro.threads = FLAGS_threads;
    Image image = renderer->Render(photo.camera_index, photo.light_index, ro);
    if (FLAGS_noise) {
      AddSensorNoise(&image, FLAGS_noise_gain, FLAGS_noise_read, PhotoRenderSeed(~FLAGS_seed, i));
    }
    if (!WriteExr(ResolvePath(FLAGS_out, photo.file), image, &error)) return Fail(error);
    bar.Update(static_cast<long>(i + 1));
  }
  return 0;
}

}  // namespace
}  // namespace ivory

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "ivory_synth --out=DIR [--teeth=1|14] [--cameras=3] [--lights=54] [--width=W --height=H] "
      "[--spp=N] [--seed=S]: writes a synthetic capture with ground truth.");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  google::InitGoogleLogging(argv[0]);
  return ivory::Main();
}
