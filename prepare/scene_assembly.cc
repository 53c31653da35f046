#include "prepare/scene_assembly.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "data/file_util.h"
#include "data/image.h"
#include "data/json_reader.h"
#include "prepare/file_list.h"

namespace ivory {
namespace {

namespace fs = std::filesystem;

bool ReadJsonFile(const std::string& path, Json* json, std::string* error) {
  std::string text;
  return ReadFile(path, &text, error) && ParseJsonText(text, path, json, error);
}

std::string FolderOf(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? "." : parent.string();
}

// `file`, relative to `from_dir` (or absolute), as a path relative to `to_dir` (the scene's
// paths are all relative to its folder, so the folders can be moved together).
std::string Rebase(const std::string& file, const std::string& from_dir,
                   const std::string& to_dir) {
  if (file.empty()) return file;
  const fs::path absolute = fs::absolute(ResolvePath(from_dir, file)).lexically_normal();
  return absolute.lexically_relative(fs::absolute(to_dir).lexically_normal()).string();
}

// A path given on the command line (relative to the working folder) relative to `to_dir`.
std::string RelativeTo(const std::string& file, const std::string& to_dir) {
  return Rebase(file, ".", to_dir);
}

void RebaseKey(Json* object, const char* key, const std::string& from, const std::string& to) {
  if (!object->is_object() || !object->contains(key)) return;
  Json& value = (*object)[key];
  if (value.is_string()) value = Rebase(value.get<std::string>(), from, to);
  if (value.is_array()) {
    for (Json& v : value) {
      if (v.is_string()) v = Rebase(v.get<std::string>(), from, to);
    }
  }
}

void RebaseEntry(Json* entry, const std::string& from, const std::string& to) {
  for (const char* key : {"enamel_mesh", "dentin_mesh", "dentin_modes", "mesh"}) {
    RebaseKey(entry, key, from, to);
  }
  if (entry->is_object() && entry->contains("surface")) {
    RebaseKey(&(*entry)["surface"], "absorption_texture", from, to);
  }
}

// The entries of `key` of each file, their paths rebased to `out_dir`. A tooth file may instead
// be one tooth object (what the tooth import writes as tooth.json).
bool CollectEntries(const std::vector<std::string>& files, const char* key,
                    const std::string& out_dir, Json* entries, std::string* error) {
  for (const std::string& file : files) {
    Json json;
    if (!ReadJsonFile(file, &json, error)) return false;
    Json list;
    if (json.is_object() && json.contains(key)) {
      list = json[key];
    } else if (std::string(key) == "teeth" && json.is_object() && json.contains("enamel_mesh")) {
      list = Json::array({json});
    } else {
      *error = file + ": no \"" + key + "\" array" +
               (std::string(key) == "teeth" ? " and not a tooth object (enamel_mesh)" : "");
      return false;
    }
    if (!list.is_array()) {
      *error = file + ": " + key + " = " + ShortDump(list) + ": expected an array";
      return false;
    }
    for (Json entry : list) {
      RebaseEntry(&entry, FolderOf(file), out_dir);
      entries->push_back(std::move(entry));
    }
  }
  return true;
}

// The cameras[] or lights[] of `file`, checked by the scene parser (errors name the file and key).
bool ReadNamedList(const std::string& file, const char* key, Json* list, Scene* parsed,
                   std::string* error) {
  Json json;
  if (!ReadJsonFile(file, &json, error)) return false;
  if (!json.is_object() || !json.contains(key) || !json[key].is_array() || json[key].empty()) {
    *error = file + ": expected a non-empty \"" + key + "\" array";
    return false;
  }
  Json fragment = Json::object();
  fragment["format"] = "ivory.scene/1";
  fragment[key] = json[key];
  SceneLoadOptions none;
  none.load_meshes = none.load_photos = false;
  if (!ParseScene(fragment.dump(), file, FolderOf(file), none, parsed, error)) return false;
  *list = json[key];
  return true;
}

std::string WithoutSuffix(const std::string& stem, const std::vector<std::string>& suffixes) {
  for (const std::string& s : suffixes) {
    if (stem.size() > s.size() && stem.compare(stem.size() - s.size(), s.size(), s) == 0) {
      return stem.substr(0, stem.size() - s.size());
    }
  }
  return stem;
}

std::string Size(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

struct Entry {
  int camera = -1, light = -1;
  std::string file;                // as given
  std::string source;              // where the pair came from (a file name or --photo_pairs item)
  std::vector<std::string> masks;  // as given
};

std::string PairName(const Scene& s, const Entry& e) {
  return s.cameras[e.camera].name + ":" + s.lights[e.light].name;
}

// CAMERA_LIGHT of `stem` against the scene's names; *camera = -1 when no split matches.
bool SplitStem(const Scene& s, const std::string& stem, const std::string& file, int* camera,
               int* light, std::string* error) {
  *camera = *light = -1;
  int matches = 0;
  for (size_t at = stem.find('_'); at != std::string::npos; at = stem.find('_', at + 1)) {
    const int c = s.FindCamera(stem.substr(0, at));
    const int l = s.FindLight(stem.substr(at + 1));
    if (c >= 0 && l >= 0) {
      *camera = c;
      *light = l;
      ++matches;
    }
  }
  if (matches > 1) {
    *error = file + ": the name " + stem + " splits into more than one CAMERA_LIGHT pair";
    return false;
  }
  return true;
}

bool CheckSize(const std::string& file, const Camera& camera, const std::string& cameras_file,
               const char* what, std::string* error) {
  Image image;
  if (!ReadImageRaw(file, &image, error)) return false;
  if (image.width != camera.width || image.height != camera.height) {
    *error = file + ": the " + what + " is " + Size(image.width, image.height) + " but camera \"" +
             camera.name + "\" (" + cameras_file + ") has width = " + std::to_string(camera.width) +
             ", height = " + std::to_string(camera.height);
    return false;
  }
  return true;
}

}  // namespace

bool AssembleScene(const SceneAssemblyOptions& o, SceneAssemblyReport* report, std::string* error,
                   bool* bad_input) {
  *bad_input = true;
  if (o.out_dir.empty()) {
    *error = "--assemble needs --out=DIR (for DIR/scene.json)";
    return false;
  }
  if (o.cameras.empty() || o.lights.empty()) {
    *error = "--assemble needs --cameras=cameras.json and --lights=lights.json";
    return false;
  }
  if (o.photos.empty() == o.photo_pairs.empty()) {
    *error =
        "--assemble needs exactly one of --photos=FILES (matched by name) and "
        "--photo_pairs=camera:light:file[:mask],...";
    return false;
  }
  const std::string& out = o.out_dir;
  Json cameras, lights;
  Scene names;  // cameras and lights, parsed
  Scene lights_only;
  if (!ReadNamedList(o.cameras, "cameras", &cameras, &names, error) ||
      !ReadNamedList(o.lights, "lights", &lights, &lights_only, error)) {
    return false;
  }
  names.lights = lights_only.lights;

  // Photo entries, by pair or by name.
  std::vector<Entry> entries;
  for (const std::string& item : o.photo_pairs) {
    std::vector<std::string> parts;
    std::stringstream ss(item);
    std::string part;
    while (std::getline(ss, part, ':')) parts.push_back(part);
    if (parts.size() < 3 || parts.size() > 4 || parts[0].empty() || parts[1].empty() ||
        parts[2].empty()) {
      *error = "--photo_pairs: " + item + ": expected camera:light:file[:mask]";
      return false;
    }
    Entry e;
    e.camera = names.FindCamera(parts[0]);
    e.light = names.FindLight(parts[1]);
    if (e.camera < 0) {
      *error = "--photo_pairs: " + item + ": camera \"" + parts[0] + "\" is not in " + o.cameras;
      return false;
    }
    if (e.light < 0) {
      *error = "--photo_pairs: " + item + ": light \"" + parts[1] + "\" is not in " + o.lights;
      return false;
    }
    e.file = parts[2];
    e.source = "--photo_pairs item " + item;
    if (parts.size() == 4 && !parts[3].empty()) e.masks.push_back(parts[3]);
    entries.push_back(e);
  }
  for (const std::string& file : o.photos) {
    const std::string stem = WithoutSuffix(fs::path(file).stem().string(), {"_linear"});
    Entry e;
    if (!SplitStem(names, stem, file, &e.camera, &e.light, error)) return false;
    if (e.camera < 0) {
      // Say which half failed: the photo without a camera, or a light lights.json lacks.
      std::string why = "no camera of " + o.cameras + " and light of " + o.lights;
      for (size_t at = stem.find('_'); at != std::string::npos; at = stem.find('_', at + 1)) {
        if (names.FindCamera(stem.substr(0, at)) >= 0) {
          why = "camera \"" + stem.substr(0, at) + "\" is in " + o.cameras + " but light \"" +
                stem.substr(at + 1) + "\" is not in " + o.lights;
        }
      }
      *error = file + ": photo " + stem + " names no CAMERA_LIGHT pair: " + why +
               " (name photos CAMERA_LIGHT[_linear].EXT or give --photo_pairs)";
      return false;
    }
    e.file = file;
    e.source = file;
    entries.push_back(e);
  }
  // One photo per camera:light pair.
  std::map<std::pair<int, int>, size_t> by_pair;
  for (size_t i = 0; i < entries.size(); ++i) {
    const auto key = std::make_pair(entries[i].camera, entries[i].light);
    const auto found = by_pair.find(key);
    if (found != by_pair.end()) {
      *error = "camera:light " + PairName(names, entries[i]) +
               " has two photos: " + entries[found->second].file + " (" +
               entries[found->second].source + ") and " + entries[i].file + " (" +
               entries[i].source + ")";
      return false;
    }
    by_pair[key] = i;
  }
  // Masks by name: CAMERA (all its photos) or CAMERA_LIGHT (one).
  for (const std::string& mask : o.masks) {
    const std::string stem = WithoutSuffix(fs::path(mask).stem().string(), {"_valid", "_mask"});
    bool used = false;
    const int camera = names.FindCamera(stem);
    int pair_camera = -1, pair_light = -1;
    if (camera < 0 && !SplitStem(names, stem, mask, &pair_camera, &pair_light, error)) {
      return false;
    }
    for (Entry& e : entries) {
      if ((camera >= 0 && e.camera == camera) ||
          (camera < 0 && e.camera == pair_camera && e.light == pair_light)) {
        e.masks.push_back(mask);
        used = true;
      }
    }
    if (!used) {
      *error = mask + ": mask " + stem +
               " names no photo (expected CAMERA or CAMERA_LIGHT, with "
               "an optional _valid or _mask, of a photo given)";
      return false;
    }
  }
  // Every photo and mask at its camera's size, before anything is written.
  for (const Entry& e : entries) {
    const Camera& camera = names.cameras[e.camera];
    if (!CheckSize(e.file, camera, o.cameras, "photo", error)) return false;
    for (const std::string& m : e.masks) {
      if (!CheckSize(m, camera, o.cameras, "mask", error)) return false;
    }
  }

  Json teeth = Json::array(), gums = Json::array(), diffuse = Json::array();
  if (!CollectEntries(o.teeth, "teeth", out, &teeth, error) ||
      !CollectEntries(o.gums, "gums", out, &gums, error) ||
      !CollectEntries(o.diffuse, "diffuse", out, &diffuse, error)) {
    return false;
  }
  Json scene = Json::object();
  scene["format"] = "ivory.scene/1";
  scene["units"] = "mm";
  if (!o.render.empty()) {
    Json r;
    if (!ReadJsonFile(o.render, &r, error)) return false;
    if (!r.is_object() || !r.contains("render")) {
      *error = o.render + ": no \"render\" object";
      return false;
    }
    scene["render"] = r["render"];
  }
  scene["cameras"] = cameras;
  scene["lights"] = lights;
  scene["teeth"] = teeth;
  scene["gums"] = gums;
  scene["diffuse"] = diffuse;
  // The masks to combine, read now; written only once everything else has passed.
  std::vector<std::pair<std::string, Image>> combined;
  Json images = Json::array();
  for (const Entry& e : entries) {
    Json image = Json::object();
    image["camera"] = names.cameras[e.camera].name;
    image["light"] = names.lights[e.light].name;
    image["file"] = RelativeTo(e.file, out);
    if (e.masks.size() == 1) image["mask"] = RelativeTo(e.masks[0], out);
    if (e.masks.size() > 1) {
      Image all;
      for (const std::string& m : e.masks) {
        Image mask;
        if (!ReadImageRaw(m, &mask, error)) return false;
        if (all.width == 0) {
          all = Image(mask.width, mask.height, 1);
          std::fill(all.pixels.begin(), all.pixels.end(), 1.f);
        }
        for (int y = 0; y < mask.height; ++y) {
          for (int x = 0; x < mask.width; ++x) {
            if (mask.at(x, y, 0) == 0.f) all.at(x, y, 0) = 0.f;
          }
        }
      }
      const std::string name =
          "masks/" + names.cameras[e.camera].name + "_" + names.lights[e.light].name + ".png";
      image["mask"] = name;
      combined.emplace_back(ResolvePath(out, name), std::move(all));
    }
    images.push_back(std::move(image));
  }
  scene["images"] = images;

  // The scene loader on the description first (no file written yet), then with every mesh and
  // photo once the combined masks exist.
  const std::string scene_file = ResolvePath(out, "scene.json");
  const std::string text = scene.dump(2) + "\n";
  SceneLoadOptions description;
  description.load_meshes = false;
  description.load_photos = false;
  Scene parsed;
  if (!ParseScene(text, scene_file, out, description, &parsed, error)) return false;
  SceneLoadOptions meshes_only;
  meshes_only.load_photos = false;
  if (!ParseScene(text, scene_file, out, meshes_only, &parsed, error)) return false;

  *bad_input = false;
  if (!MakeDirectories(out, error)) return false;
  if (!combined.empty() && !MakeDirectories(ResolvePath(out, "masks"), error)) return false;
  for (const auto& [path, mask] : combined) {
    if (!WriteMaskPng(path, mask, error)) return false;
  }
  SceneLoadOptions everything;
  if (!ParseScene(text, scene_file, out, everything, &report->scene, error)) {
    for (const auto& c : combined) std::remove(c.first.c_str());
    *bad_input = true;
    return false;
  }
  if (!WriteFileAtomic(scene_file, text, error)) return false;
  report->scene_file = scene_file;
  report->photos = static_cast<int>(entries.size());
  report->combined_masks = static_cast<int>(combined.size());
  return true;
}

int RunSceneAssembly(const SceneAssemblyFlags& f) {
  SceneAssemblyOptions o;
  std::string error;
  o.cameras = f.cameras;
  o.lights = f.lights;
  o.render = f.render;
  o.out_dir = f.out;
  o.photo_pairs = SplitList(f.photo_pairs);
  if (!ExpandFileList("teeth", f.teeth, &o.teeth, &error) ||
      !ExpandFileList("gums", f.gums, &o.gums, &error) ||
      !ExpandFileList("diffuse", f.diffuse, &o.diffuse, &error) ||
      !ExpandFileList("photos", f.photos, &o.photos, &error) ||
      !ExpandFileList("masks", f.masks, &o.masks, &error)) {
    std::fprintf(stderr, "ivory_prepare: %s\n", error.c_str());
    return 2;
  }
  SceneAssemblyReport report;
  bool bad_input = true;
  if (!AssembleScene(o, &report, &error, &bad_input)) {
    std::fprintf(stderr, "ivory_prepare: %s\n", error.c_str());
    return bad_input ? 2 : 1;
  }
  const Scene& s = report.scene;
  std::fprintf(stderr,
               "ivory_prepare: wrote %s: %zu cameras, %zu lights, %zu teeth, %zu gums, %zu "
               "diffuse, %d photos (%d masks combined), loaded back with every mesh and photo\n",
               report.scene_file.c_str(), s.cameras.size(), s.lights.size(), s.teeth.size(),
               s.gums.size(), s.diffuse.size(), report.photos, report.combined_masks);
  return 0;
}

}  // namespace ivory
