// ivory_export: a scene (or a fit) for other renderers. --format=blender writes one Python
// script for Blender Cycles (data/blender_export.h says what maps exactly and what not).
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <cstdio>
#include <string>

#include "data/blender_export.h"
#include "data/file_util.h"
#include "data/scene.h"

DEFINE_string(scene, "", "Scene file (ivory.scene/1), e.g. a capture's scene.json or a fit.json.");
DEFINE_string(format, "blender", "Target: 'blender' (a Python script for Blender Cycles).");
DEFINE_string(out, "", "Output folder; receives scene_cycles.py.");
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
  if (FLAGS_format != "blender") {
    std::fprintf(stderr,
                 "ivory_export: --format=%s: the formats are 'blender' (glTF is not written "
                 "yet)\n",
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
  BlenderExportOptions options;
  options.threads = FLAGS_threads;
  const BlenderExport exported = ExportBlenderScript(scene, options);
  const std::string path = FLAGS_out + "/scene_cycles.py";
  if (!MakeDirectories(FLAGS_out, &error) || !WriteFileAtomic(path, exported.script, &error)) {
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
      "  ivory_export --scene=fit.json --format=blender --out=DIR\n"
      "writes DIR/scene_cycles.py; `blender -b --factory-startup --python scene_cycles.py` run "
      "in DIR builds the scene in Cycles and renders every photo to CAMERA_LIGHT.exr (linear), "
      "the names ivory_render writes.");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  google::InitGoogleLogging(argv[0]);
  return ivory::Run();
}
