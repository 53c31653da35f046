// ivory_render: renders the photos of a scene (or of a fit) with the volumetric path tracer.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "data/file_util.h"
#include "data/image.h"
#include "data/scene.h"
#include "render/progress_bar.h"
#include "render/renderer.h"

DEFINE_string(scene, "", "Scene file (ivory.scene/1), e.g. a capture's scene.json or a fit.json.");
DEFINE_string(out, "", "Output folder; receives CAMERA_LIGHT.exr (linear) and CAMERA_LIGHT.png.");
DEFINE_int32(spp, 0, "Samples per pixel (0: the scene's render.spp).");
DEFINE_uint64(seed, 0, "Random seed (0: the scene's render.seed).");
DEFINE_int32(threads, 0, "Worker threads (0: every core). The image does not depend on it.");
DEFINE_int32(max_depth, -1, "Scattering vertices per path (-1: the scene's render.max_depth).");
DEFINE_string(images, "all",
              "Which photos: 'all' (every entry of the scene's images, or every camera x light "
              "when it has none) or a comma-separated list CAMERA:LIGHT,...");
DEFINE_int32(roulette_depth, 5,
             "Russian roulette from this many scattering vertices on (survival probability: the "
             "path weight's largest channel, at most 1). Larger: fewer early terminations, more "
             "time per path.");
DEFINE_bool(equiangular, true,
            "Every medium segment connects to the light once: from the vertex its flight scatters "
            "at, or, when the flight passes, from a point drawn towards the light (equiangular), "
            "combined by MIS; false: from the scattering vertices only. Unbiased either way.");
DEFINE_bool(stratify, true,
            "Stratify the first random numbers of each path over the pixel's samples (a padded "
            "scrambled Sobol net); false: independent numbers. Unbiased either way.");
DEFINE_bool(beauty, false, "Beauty pass: GGX highlights in place of the mirror reflection.");
DEFINE_double(roughness, 0.12, "GGX alpha of the beauty pass's reflection lobe.");
DEFINE_double(exposure, 1.0, "Scale applied to the PNG previews (not to the EXR).");

namespace ivory {
namespace {

constexpr int kExitBadInput = 2;

bool SelectImages(const Scene& scene, const std::string& spec,
                  std::vector<std::pair<int, int>>* pairs, std::string* error) {
  if (spec == "all") {
    for (const Photo& p : scene.images) pairs->push_back({p.camera_index, p.light_index});
    if (pairs->empty()) {
      for (int c = 0; c < static_cast<int>(scene.cameras.size()); ++c) {
        for (int l = 0; l < static_cast<int>(scene.lights.size()); ++l) pairs->push_back({c, l});
      }
    }
    return true;
  }
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const size_t colon = item.find(':');
    if (colon == std::string::npos) {
      *error = "--images: '" + item + "' is not CAMERA:LIGHT";
      return false;
    }
    const int c = scene.FindCamera(item.substr(0, colon));
    const int l = scene.FindLight(item.substr(colon + 1));
    if (c < 0) {
      *error = "--images: no camera named '" + item.substr(0, colon) + "'";
      return false;
    }
    if (l < 0) {
      *error = "--images: no light named '" + item.substr(colon + 1) + "'";
      return false;
    }
    pairs->push_back({c, l});
  }
  return true;
}

int Main() {
  if (FLAGS_scene.empty() || FLAGS_out.empty()) {
    std::fprintf(stderr, "ivory_render: --scene and --out are required (see --help)\n");
    return kExitBadInput;
  }
  if (FLAGS_spp < 0 || FLAGS_threads < 0 || FLAGS_roughness <= 0 || FLAGS_roughness > 1) {
    std::fprintf(stderr, "ivory_render: --spp and --threads must be >= 0, --roughness in (0, 1]\n");
    return kExitBadInput;
  }
  if (FLAGS_roulette_depth < 0) {
    std::fprintf(stderr, "ivory_render: --roulette_depth=%d must be >= 0\n", FLAGS_roulette_depth);
    return kExitBadInput;
  }
  std::string error;
  Scene scene;
  SceneLoadOptions load;
  load.load_photos = false;  // rendering needs no photos
  if (!LoadScene(FLAGS_scene, load, &scene, &error)) {
    std::fprintf(stderr, "ivory_render: %s\n", error.c_str());
    return kExitBadInput;
  }
  std::vector<std::pair<int, int>> pairs;
  if (!SelectImages(scene, FLAGS_images, &pairs, &error)) {
    std::fprintf(stderr, "ivory_render: %s\n", error.c_str());
    return kExitBadInput;
  }
  std::unique_ptr<Renderer> renderer = Renderer::Create(scene, &error);
  if (!renderer) {
    std::fprintf(stderr, "ivory_render: %s: %s\n", FLAGS_scene.c_str(), error.c_str());
    return kExitBadInput;
  }
  if (!MakeDirectories(FLAGS_out, &error)) {
    std::fprintf(stderr, "ivory_render: %s\n", error.c_str());
    return 1;
  }

  RenderOptions options;
  options.spp = FLAGS_spp;
  options.seed = FLAGS_seed;
  options.threads = FLAGS_threads;
  options.max_depth = FLAGS_max_depth;
  options.roulette_depth = FLAGS_roulette_depth;
  options.stratified = FLAGS_stratify;
  options.equiangular_light = FLAGS_equiangular;
  options.beauty = FLAGS_beauty;
  options.beauty_roughness = FLAGS_roughness;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const Camera& camera = scene.cameras[pairs[i].first];
    const PointLight& light = scene.lights[pairs[i].second];
    const std::string stem = FLAGS_out + "/" + camera.name + "_" + light.name;
    const std::string label = camera.name + "_" + light.name + " (" + std::to_string(i + 1) +
                              "/" + std::to_string(pairs.size()) + ")";
    std::unique_ptr<ProgressBar> progress;
    RenderOptions o = options;
    o.progress = [&](int done, int total) {
      if (!progress) progress = std::make_unique<ProgressBar>(label, total);
      progress->Update(done);
    };
    RenderStats stats;
    const Image image = renderer->Render(pairs[i].first, pairs[i].second, o, &stats);
    if (!WriteExr(stem + ".exr", image, &error) ||
        !WritePng(stem + ".png", image, &error, static_cast<float>(FLAGS_exposure))) {
      std::fprintf(stderr, "ivory_render: %s\n", error.c_str());
      return 1;
    }
    LOG(INFO) << stem << ".exr: " << image.width << "x" << image.height << ", " << stats.seconds
              << " s, " << stats.paths / stats.seconds * 1e-6 << " Mpaths/s, "
              << stats.rays / stats.seconds * 1e-6 << " Mrays/s on " << stats.threads_used
              << " thread(s)";
  }
  return 0;
}

}  // namespace
}  // namespace ivory

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "renders the photos of an ivory scene.\n"
      "  ivory_render --scene=capture/scene.json --out=renders [--spp=N] [--images=all|CAM:LIGHT,...]\n"
      "Writes OUT/CAMERA_LIGHT.exr (linear RGB) and OUT/CAMERA_LIGHT.png (sRGB preview).");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  FLAGS_logtostderr = true;
  google::InitGoogleLogging(argv[0]);
  return ivory::Main();
}
