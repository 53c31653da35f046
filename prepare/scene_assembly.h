// One assembling command (issue 18, part 5): cameras (cameras.json of the camera import), lights
// (lights.json of the light calibration), teeth (tooth.json of the tooth import), optional gums
// and diffuse objects, photos and masks, put together as a complete ivory.scene/1 scene.json,
// every path relative to the output folder, validated by the scene loader itself (all meshes and
// photos read) before it is renamed into place.
//
// Matching photos to cameras and lights: an explicit pair list (camera:light:file[:mask]), or the
// file name. A photo's stem, with a trailing "_linear" (what --photos writes) removed, must be
// CAMERA_LIGHT for a camera of cameras.json and a light of lights.json (names may hold '_': every
// split at a '_' is tried, and more than one match is an error). A mask's stem, with a trailing
// "_valid" or "_mask" removed, is CAMERA (every photo of that camera) or CAMERA_LIGHT (that
// photo). A photo's mask is the AND of every mask that names it; when that is more than one file,
// the AND is written to OUT/masks/CAMERA_LIGHT.png and the scene points there.
#ifndef IVORY_PREPARE_SCENE_ASSEMBLY_H_
#define IVORY_PREPARE_SCENE_ASSEMBLY_H_

#include <string>
#include <vector>

#include "data/scene.h"

namespace ivory {

struct SceneAssemblyOptions {
  std::string cameras;                   // a cameras.json (or any JSON with cameras[])
  std::string lights;                    // a lights.json (or any JSON with lights[])
  std::vector<std::string> teeth;        // tooth.json files: one tooth object, or JSON with teeth[]
  std::vector<std::string> gums;         // JSON files with gums[]
  std::vector<std::string> diffuse;      // JSON files with diffuse[]
  std::vector<std::string> photos;       // matched by file name
  std::vector<std::string> masks;        // matched by file name
  std::vector<std::string> photo_pairs;  // "camera:light:file[:mask]", instead of photos/masks
  std::string render;                    // optional JSON whose "render" object is taken as is
  std::string out_dir;                   // writes out_dir/scene.json
};

struct SceneAssemblyReport {
  std::string scene_file;
  int photos = 0;
  int combined_masks = 0;  // masks written as the AND of several
  Scene scene;             // as loaded back by the scene loader (meshes and photos)
};

// The command line's form: comma-separated lists, globs allowed in the file lists.
struct SceneAssemblyFlags {
  std::string cameras, lights, teeth, gums, diffuse, photos, masks, photo_pairs, render, out;
};

// ivory_prepare --assemble: expands the lists, assembles, prints what was written; the exit
// status (0; 2 bad input, nothing written; 1 a write failed).
int RunSceneAssembly(const SceneAssemblyFlags& flags);

// Reads and checks everything, writes out_dir/scene.json atomically. On bad input false with
// *error naming the file, the key or name, and the value, and *bad_input true (exit 2); nothing
// written. *bad_input false: a write failed (exit 1).
bool AssembleScene(const SceneAssemblyOptions& options, SceneAssemblyReport* report,
                   std::string* error, bool* bad_input);

}  // namespace ivory

#endif  // IVORY_PREPARE_SCENE_ASSEMBLY_H_
