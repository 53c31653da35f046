// ivory_export: a scene (or a fit) for other renderers. --format=blender writes one Python
// script for Blender Cycles (data/blender_export.h says what maps exactly and what not).
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <cstdio>
#include <string>

#include "data/blender_export.h"
#include "data/file_util.h"
#include "data/gltf_export.h"
#include "data/scene.h"

DEFINE_string(scene, "", "Scene file (ivory.scene/1), e.g. a capture's scene.json or a fit.json.");
DEFINE_string(format, "blender",
              "Target: 'blender' (DIR/scene_cycles.py, a Python script for Blender Cycles) or "
              "'gltf' (DIR/scene.gltf and scene.bin, glTF 2.0 with KHR_materials_volume, "
              "_transmission and _ior, for real-time engines).");
DEFINE_string(out, "", "Output folder.");
DEFINE_int32(threads, 0, "Cycles render threads written into the script (0: every core).");

namespace ivory {
namespace {

constexpr int kExitBadInput = 2;

int Run() {
  std::string error;
  if (FLAGS_scene.empty() || FLAGS_out.empty()) {
    std::fprintf(stderr, "ivory_export: --scene and --out are required (see --help)\n");
    return kExitBadInput;
  }
  if (FLAGS_format != "blender" && FLAGS_format != "gltf") {
    std::fprintf(stderr, "ivory_export: --format=%s: the formats are 'blender' and 'gltf'\n",
                 FLAGS_format.c_str());
    return kExitBadInput;
  }
  if (FLAGS_threads < 0) {
    std::fprintf(stderr, "ivory_export: --threads=%d: must be >= 0\n", FLAGS_threads);
    return kExitBadInput;
  }
  Scene scene;
  SceneLoadOptions load;
  load.load_photos = false;
  if (!LoadScene(FLAGS_scene, load, &scene, &error)) {
    std::fprintf(stderr, "ivory_export: %s\n", error.c_str());
    return kExitBadInput;
  }
  if (!MakeDirectories(FLAGS_out, &error)) {
    std::fprintf(stderr, "ivory_export: %s\n", error.c_str());
    return 1;
  }
  if (FLAGS_format == "gltf") {
    const GltfExport exported = ExportGltf(scene, "scene.bin");
    // The buffer first: a .gltf never names a buffer that is not there.
    if (!WriteFileAtomic(FLAGS_out + "/scene.bin", exported.bin, &error) ||
        !WriteFileAtomic(FLAGS_out + "/scene.gltf", exported.json, &error)) {
      std::fprintf(stderr, "ivory_export: %s\n", error.c_str());
      return 1;
    }
    for (const std::string& w : exported.warnings) {
      std::fprintf(stderr, "ivory_export: approximation: %s\n", w.c_str());
    }
    std::printf("wrote %s/scene.gltf and scene.bin (%zu bytes)\n", FLAGS_out.c_str(),
                exported.bin.size());
    return 0;
  }
  BlenderExportOptions options;
  options.threads = FLAGS_threads;
  const BlenderExport exported = ExportBlenderScript(scene, options);
  const std::string path = FLAGS_out + "/scene_cycles.py";
  if (!WriteFileAtomic(path, exported.script, &error)) {
    std::fprintf(stderr, "ivory_export: %s\n", error.c_str());
    return 1;
  }
  for (const std::string& w : exported.warnings) {
    std::fprintf(stderr, "ivory_export: approximation: %s\n", w.c_str());
  }
  std::printf("wrote %s (%s); render it with:\n  cd %s && blender -b --factory-startup --python "
              "scene_cycles.py -- [--spp=N] [--threads=T] [--images=CAMERA:LIGHT,...]\n",
              path.c_str(), exported.warnings.empty() ? "exact" : "approximations listed above",
              FLAGS_out.c_str());
  return 0;
}

}  // namespace
}  // namespace ivory

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "Exports an ivory scene to another renderer.\n"
      "  ivory_export --scene=fit.json --format=blender|gltf --out=DIR\n"
      "writes DIR/scene_cycles.py; `blender -b --factory-startup --python scene_cycles.py` run "
      "in DIR builds the scene in Cycles and renders every photo to CAMERA_LIGHT.exr (linear), "
      "the names ivory_render writes; gltf writes DIR/scene.gltf + scene.bin (approximations "
      "named on stderr).");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  google::InitGoogleLogging(argv[0]);
  return ivory::Run();
}
