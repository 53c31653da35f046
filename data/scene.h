// The ivory scene (`ivory.scene/1`, ../shared/design/scene-format.md): what is in a capture,
// the cameras, lights and photos, and the appearance parameters. The same structure is read
// from scene.json, written back as fit.json, and rendered.
#ifndef IVORY_DATA_SCENE_H_
#define IVORY_DATA_SCENE_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "data/image.h"
#include "data/mesh.h"
#include "model/medium.h"
#include "model/rgb.h"
#include "model/surface.h"

namespace ivory {

struct RenderSettings {
  int max_depth = 64;        // scattering vertices per path (volume or diffuse)
  int spp = 64;              // samples per pixel
  uint64_t seed = 1;         // seed of the image pass
  double blend_scale = 0.25; // s of the sigmoid blend at the dentin surface, mm
};

// OpenCV pinhole: x right, y down, z forward.
struct Camera {
  std::string name;
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  Eigen::Matrix<double, 3, 4> world_to_camera = Eigen::Matrix<double, 3, 4>::Identity();
};

// Point light; radiant intensity per channel.
struct PointLight {
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Rgb intensity = Rgb::Zero();
};

struct Tooth {
  std::string name;
  std::string enamel_mesh_file;  // as written in the scene file
  std::string dentin_mesh_file;
  std::vector<std::string> dentin_mode_files;  // exactly 3, or none
  Eigen::Vector3d dentin_weights = Eigen::Vector3d::Zero();
  Medium enamel;
  Medium dentin;
  Surface surface;

  // Loaded geometry.
  TriangleMesh enamel_mesh;
  TriangleMesh dentin_mesh;               // B0
  std::vector<TriangleMesh> dentin_modes;  // B1..B3, same vertex count and order as B0
};

struct Gums {
  std::string name;
  std::string mesh_file;
  Medium medium;
  Surface surface = [] {
    Surface s;
    s.eta = 1.33;
    return s;
  }();
  TriangleMesh mesh;
};

// A Lambertian proxy (the oral cavity); it blocks light.
struct DiffuseObject {
  std::string name;
  std::string mesh_file;
  Rgb albedo = Rgb::Constant(0.3);
  TriangleMesh mesh;
};

struct Photo {
  std::string camera;  // names of cameras[] and lights[]
  std::string light;
  std::string file;    // as written in the scene file; may be empty in a synthetic template
  std::string mask_file;
  int camera_index = -1;  // resolved on load
  int light_index = -1;
  Image image;  // linear RGB, loaded when the file exists and loading photos was requested
  Image mask;   // one channel, 1 valid / 0 invalid; empty when there is no mask
};

struct Scene {
  std::string format = "ivory.scene/1";
  std::string units = "mm";
  RenderSettings render;
  std::vector<Camera> cameras;
  std::vector<PointLight> lights;
  std::vector<Tooth> teeth;
  std::vector<Gums> gums;
  std::vector<DiffuseObject> diffuse;
  std::vector<Photo> images;

  std::string base_dir;  // folder of the scene file; relative paths are relative to it

  int FindCamera(const std::string& name) const;
  int FindLight(const std::string& name) const;
};

// Meshes a scene may have in all (two per tooth, one per gums and diffuse object): the renderer
// keeps the media a path is inside as a bit set of this size (render/medium_state.h).
constexpr int kMaxSceneMeshes = 128;

struct SceneLoadOptions {
  bool load_meshes = true;  // read and check every mesh
  bool load_photos = true;  // read and check every photo and mask (must exist)
};

// Reads and validates a scene file. On any problem returns false with *error naming the file,
// the key path (e.g. `teeth[0].enamel.albedo[2]`) and the offending value.
bool LoadScene(const std::string& path, const SceneLoadOptions& options, Scene* scene,
               std::string* error);

// Parses scene JSON text (no file access besides meshes/photos under `base_dir`, as options
// say). `source_name` is used in messages.
bool ParseScene(const std::string& json_text, const std::string& source_name,
                const std::string& base_dir, const SceneLoadOptions& options, Scene* scene,
                std::string* error);

// Serialises the description (parameters, file names) — not the loaded meshes or pixels.
std::string SceneToJson(const Scene& scene);

// Writes SceneToJson(scene) to `path` atomically (temporary file + rename).
bool WriteScene(const std::string& path, const Scene& scene, std::string* error);

}  // namespace ivory

#endif  // IVORY_DATA_SCENE_H_
