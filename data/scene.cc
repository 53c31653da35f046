#include "data/scene.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "data/file_util.h"
#include "data/json_reader.h"

namespace ivory {

int Scene::FindCamera(const std::string& name) const {
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (cameras[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

int Scene::FindLight(const std::string& name) const {
  for (size_t i = 0; i < lights.size(); ++i) {
    if (lights[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

namespace {

constexpr char kFormat[] = "ivory.scene/1";
constexpr char kUnits[] = "mm";
// Tolerance on R R^T = I for the rotation part of world_to_camera.
constexpr double kOrthonormalTolerance = 1e-6;

std::string Quote(const std::string& s) { return Json(s).dump(); }

// The triangles as a sorted list, each rotated to start at its smallest index: two meshes with
// the same connectivity compare equal whatever the triangle order or starting corner.
std::vector<std::array<int, 3>> CanonicalTriangles(const TriangleMesh& mesh) {
  std::vector<std::array<int, 3>> out;
  out.reserve(mesh.triangles.size());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    int k = 0;
    if (t[1] < t[k]) k = 1;
    if (t[2] < t[k]) k = 2;
    out.push_back({t[k], t[(k + 1) % 3], t[(k + 2) % 3]});
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string Resolution(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

std::string FormatFloat(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}

// Parses the description (JSON only), then resolves names, then reads the referenced files.
// Every step stops at the first problem, whose message the JsonReader keeps.
class SceneParser {
 public:
  SceneParser(const std::string& source, const std::string& base_dir,
              const SceneLoadOptions& options)
      : r_(source), base_dir_(base_dir), options_(options) {}

  bool Parse(const Json& root, Scene* s) {
    return ParseDescription(root, s) && CheckNames(*s) && CheckMeshCount(*s) && ResolveImages(s) &&
           (!options_.load_meshes || LoadGeometry(s)) && (!options_.load_photos || LoadPhotos(s));
  }

  const std::string& error() const { return r_.error(); }

 private:
  // ---- description ----

  bool ParseDescription(const Json& root, Scene* s) {
    if (!r_.CheckObject(root, "",
                        {"format", "units", "render", "cameras", "lights", "teeth", "gums",
                         "diffuse", "images"})) {
      return false;
    }
    const Json* format = r_.Require(root, "", "format");
    if (format == nullptr || !r_.ReadString(*format, "format", &s->format)) return false;
    if (s->format != kFormat) {
      return r_.FailValue("format", *format, std::string("expected \"") + kFormat + "\"");
    }
    if (const Json* units = JsonReader::Optional(root, "units")) {
      if (!r_.ReadString(*units, "units", &s->units)) return false;
      if (s->units != kUnits) {
        return r_.FailValue("units", *units, std::string("expected \"") + kUnits + "\"");
      }
    }
    if (const Json* render = JsonReader::Optional(root, "render")) {
      if (!ParseRender(*render, "render", &s->render)) return false;
    }
    return ParseList(root, "cameras", &s->cameras, &SceneParser::ParseCamera) &&
           ParseList(root, "lights", &s->lights, &SceneParser::ParseLight) &&
           ParseList(root, "teeth", &s->teeth, &SceneParser::ParseTooth) &&
           ParseList(root, "gums", &s->gums, &SceneParser::ParseGums) &&
           ParseList(root, "diffuse", &s->diffuse, &SceneParser::ParseDiffuse) &&
           ParseList(root, "images", &s->images, &SceneParser::ParsePhoto);
  }

  // An absent list is empty (the format allows it for every list; a scene without cameras or
  // lights is valid but renders nothing).
  template <typename T>
  bool ParseList(const Json& root, const char* key, std::vector<T>* out,
                 bool (SceneParser::*parse)(const Json&, const std::string&, T*)) {
    out->clear();
    const Json* list = JsonReader::Optional(root, key);
    if (list == nullptr) return true;
    if (!r_.CheckArray(*list, key)) return false;
    out->resize(list->size());
    for (size_t i = 0; i < list->size(); ++i) {
      if (!(this->*parse)((*list)[i], JoinIndex(key, i), &(*out)[i])) return false;
    }
    return true;
  }

  bool Number(const Json& obj, const std::string& path, const char* key, const Interval& range,
              double* out) {
    const Json* v = r_.Require(obj, path, key);
    return v != nullptr && r_.ReadNumber(*v, JoinKey(path, key), range, out);
  }

  bool Int(const Json& obj, const std::string& path, const char* key, int64_t lo, int* out) {
    const Json* v = r_.Require(obj, path, key);
    int64_t value = 0;
    if (v == nullptr || !r_.ReadInteger(*v, JoinKey(path, key), lo, INT_MAX, &value)) {
      return false;
    }
    *out = static_cast<int>(value);
    return true;
  }

  bool Triple(const Json& obj, const std::string& path, const char* key, const Interval& range,
              const char* what, double* out) {
    const Json* v = r_.Require(obj, path, key);
    return v != nullptr && r_.ReadVector(*v, JoinKey(path, key), 3, range, what, out);
  }

  bool RgbMember(const Json& obj, const std::string& path, const char* key, const Interval& range,
                 Rgb* out) {
    return Triple(obj, path, key, range, "an RGB triple", out->data());
  }

  bool String(const Json& obj, const std::string& path, const char* key, std::string* out) {
    const Json* v = r_.Require(obj, path, key);
    return v != nullptr && r_.ReadString(*v, JoinKey(path, key), out);
  }

  bool Name(const Json& obj, const std::string& path, const char* key, std::string* out) {
    const Json* v = r_.Require(obj, path, key);
    return v != nullptr && r_.ReadName(*v, JoinKey(path, key), out);
  }

  bool ParseRender(const Json& v, const std::string& path, RenderSettings* out) {
    if (!r_.CheckObject(v, path, {"max_depth", "spp", "seed", "blend_scale"})) return false;
    if (JsonReader::Optional(v, "max_depth") && !Int(v, path, "max_depth", 1, &out->max_depth)) {
      return false;
    }
    if (JsonReader::Optional(v, "spp") && !Int(v, path, "spp", 1, &out->spp)) return false;
    if (const Json* seed = JsonReader::Optional(v, "seed")) {
      if (!r_.ReadUnsigned(*seed, JoinKey(path, "seed"), &out->seed)) return false;
    }
    if (JsonReader::Optional(v, "blend_scale") &&
        !Number(v, path, "blend_scale", Interval::Positive(), &out->blend_scale)) {
      return false;
    }
    return true;
  }

  bool ParseCamera(const Json& v, const std::string& path, Camera* c) {
    if (!r_.CheckObject(v, path,
                        {"name", "width", "height", "fx", "fy", "cx", "cy", "world_to_camera"}) ||
        !Name(v, path, "name", &c->name) || !Int(v, path, "width", 1, &c->width) ||
        !Int(v, path, "height", 1, &c->height) ||
        !Number(v, path, "fx", Interval::Positive(), &c->fx) ||
        !Number(v, path, "fy", Interval::Positive(), &c->fy) ||
        !Number(v, path, "cx", Interval::Any(), &c->cx) ||
        !Number(v, path, "cy", Interval::Any(), &c->cy)) {
      return false;
    }
    const std::string mpath = JoinKey(path, "world_to_camera");
    const Json* m = r_.Require(v, path, "world_to_camera");
    if (m == nullptr) return false;
    if (!m->is_array() || m->size() != 3) {
      return r_.FailValue(mpath, *m, "expected 3 rows of 4 numbers ([R|t])");
    }
    for (int row = 0; row < 3; ++row) {
      double values[4];
      if (!r_.ReadVector((*m)[row], JoinIndex(mpath, row), 4, Interval::Any(), "a matrix row",
                         values)) {
        return false;
      }
      for (int col = 0; col < 4; ++col) c->world_to_camera(row, col) = values[col];
    }
    const Eigen::Matrix3d r = c->world_to_camera.leftCols<3>();
    const double deviation =
        (r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (deviation > kOrthonormalTolerance) {
      return r_.FailValue(
          mpath, *m,
          "rotation part is not orthonormal (max |R R^T - I| = " + FormatFloat(deviation) + ")");
    }
    if (r.determinant() < 0) {
      return r_.FailValue(mpath, *m, "rotation part has determinant -1 (a reflection)");
    }
    return true;
  }

  bool ParseLight(const Json& v, const std::string& path, PointLight* l) {
    return r_.CheckObject(v, path, {"name", "position", "intensity"}) &&
           Name(v, path, "name", &l->name) &&
           Triple(v, path, "position", Interval::Any(), "a 3D position", l->position.data()) &&
           RgbMember(v, path, "intensity", Interval::NonNegative(), &l->intensity);
  }

  bool ParseMedium(const Json& obj, const std::string& parent, const char* key, Medium* m) {
    const Json* v = r_.Require(obj, parent, key);
    if (v == nullptr) return false;
    const std::string path = JoinKey(parent, key);
    if (!r_.CheckObject(*v, path, {"sigma_t", "albedo", "phase"}) ||
        !RgbMember(*v, path, "sigma_t", Interval::Positive(), &m->sigma_t) ||
        !RgbMember(*v, path, "albedo", Interval::Closed(0, 1), &m->albedo)) {
      return false;
    }
    const Json* phase = r_.Require(*v, path, "phase");
    if (phase == nullptr) return false;
    const std::string ppath = JoinKey(path, "phase");
    return r_.CheckObject(*phase, ppath, {"beta", "g1", "g2"}) &&
           RgbMember(*phase, ppath, "beta", Interval::Closed(0, 1), &m->phase.beta) &&
           RgbMember(*phase, ppath, "g1", Interval::Open(-1, 1), &m->phase.g1) &&
           RgbMember(*phase, ppath, "g2", Interval::Open(-1, 1), &m->phase.g2);
  }

  bool ParseSurface(const Json& obj, const std::string& parent, const char* key, Surface* s) {
    const Json* v = r_.Require(obj, parent, key);
    if (v == nullptr) return false;
    const std::string path = JoinKey(parent, key);
    if (!r_.CheckObject(*v, path, {"eta", "absorption", "absorption_texture"}) ||
        !Number(*v, path, "eta", Interval::AtLeast(1), &s->eta)) {
      return false;
    }
    const Json* absorption = JsonReader::Optional(*v, "absorption");
    const Json* texture = JsonReader::Optional(*v, "absorption_texture");
    if (absorption != nullptr && texture != nullptr) {
      return r_.Fail(path, "give either \"absorption\" or \"absorption_texture\", not both");
    }
    s->absorption = Rgb::Ones();  // a clear layer when neither is given
    s->texture_file.clear();
    s->texture = AbsorptionTexture();
    if (absorption != nullptr) {
      return RgbMember(*v, path, "absorption", Interval::LeftOpen(0, 1), &s->absorption);
    }
    if (texture != nullptr) {
      return r_.ReadName(*texture, JoinKey(path, "absorption_texture"), &s->texture_file);
    }
    return true;
  }

  bool ParseTooth(const Json& v, const std::string& path, Tooth* t) {
    if (!r_.CheckObject(v, path,
                        {"name", "enamel_mesh", "dentin_mesh", "dentin_modes", "dentin_weights",
                         "enamel", "dentin", "surface"}) ||
        !Name(v, path, "name", &t->name) || !Name(v, path, "enamel_mesh", &t->enamel_mesh_file) ||
        !Name(v, path, "dentin_mesh", &t->dentin_mesh_file)) {
      return false;
    }
    t->dentin_mode_files.clear();
    if (const Json* modes = JsonReader::Optional(v, "dentin_modes")) {
      const std::string mpath = JoinKey(path, "dentin_modes");
      if (!modes->is_array() || modes->size() != 3) {
        return r_.FailValue(mpath, *modes,
                            "expected an array of 3 mesh files (buccal, proximal, occlusal)");
      }
      t->dentin_mode_files.resize(3);
      for (size_t k = 0; k < 3; ++k) {
        if (!r_.ReadName((*modes)[k], JoinIndex(mpath, k), &t->dentin_mode_files[k])) {
          return false;
        }
      }
    }
    t->dentin_weights.setZero();
    if (const Json* w = JsonReader::Optional(v, "dentin_weights")) {
      const std::string wpath = JoinKey(path, "dentin_weights");
      if (!r_.ReadVector(*w, wpath, 3, Interval::Any(), "3 blend-shape weights",
                         t->dentin_weights.data())) {
        return false;
      }
      // Weights without modes would be silently ignored by the renderer.
      if (t->dentin_mode_files.empty() && !t->dentin_weights.isZero(0)) {
        return r_.FailValue(wpath, *w, "nonzero weights need \"dentin_modes\"");
      }
    }
    return ParseMedium(v, path, "enamel", &t->enamel) &&
           ParseMedium(v, path, "dentin", &t->dentin) &&
           ParseSurface(v, path, "surface", &t->surface);
  }

  bool ParseGums(const Json& v, const std::string& path, Gums* g) {
    return r_.CheckObject(v, path, {"name", "mesh", "medium", "surface"}) &&
           Name(v, path, "name", &g->name) && Name(v, path, "mesh", &g->mesh_file) &&
           ParseMedium(v, path, "medium", &g->medium) &&
           ParseSurface(v, path, "surface", &g->surface);
  }

  bool ParseDiffuse(const Json& v, const std::string& path, DiffuseObject* d) {
    return r_.CheckObject(v, path, {"name", "mesh", "albedo"}) && Name(v, path, "name", &d->name) &&
           Name(v, path, "mesh", &d->mesh_file) &&
           RgbMember(v, path, "albedo", Interval::Closed(0, 1), &d->albedo);
  }

  bool ParsePhoto(const Json& v, const std::string& path, Photo* p) {
    if (!r_.CheckObject(v, path, {"camera", "light", "file", "mask"}) ||
        !Name(v, path, "camera", &p->camera) || !Name(v, path, "light", &p->light) ||
        !String(v, path, "file", &p->file)) {  // empty in a synthetic template
      return false;
    }
    p->mask_file.clear();
    if (const Json* mask = JsonReader::Optional(v, "mask")) {
      if (!r_.ReadName(*mask, JoinKey(path, "mask"), &p->mask_file)) return false;
    }
    return true;
  }

  // ---- names ----

  template <typename T>
  bool Unique(const std::vector<T>& items, const char* list) {
    std::map<std::string, size_t> first;
    for (size_t i = 0; i < items.size(); ++i) {
      auto [it, inserted] = first.emplace(items[i].name, i);
      if (!inserted) {
        return r_.FailValue(JoinKey(JoinIndex(list, i), "name"), Json(items[i].name),
                            "duplicate of " + JoinKey(JoinIndex(list, it->second), "name"));
      }
    }
    return true;
  }

  bool CheckNames(const Scene& s) {
    return Unique(s.cameras, "cameras") && Unique(s.lights, "lights") && Unique(s.teeth, "teeth") &&
           Unique(s.gums, "gums") && Unique(s.diffuse, "diffuse");
  }

  bool CheckMeshCount(const Scene& s) {
    const size_t meshes = 2 * s.teeth.size() + s.gums.size() + s.diffuse.size();
    if (meshes <= size_t(kMaxSceneMeshes)) return true;
    return r_.Fail("diffuse", std::to_string(s.teeth.size()) + " teeth, " +
                                  std::to_string(s.gums.size()) + " gums and " +
                                  std::to_string(s.diffuse.size()) + " diffuse objects make " +
                                  std::to_string(meshes) + " meshes; at most " +
                                  std::to_string(kMaxSceneMeshes) +
                                  " are supported (two per tooth)");
  }

  template <typename T>
  static std::string NameList(const std::vector<T>& items) {
    std::string list;
    for (const T& item : items) list += (list.empty() ? "" : ", ") + item.name;
    return list.empty() ? "none" : list;
  }

  bool ResolveImages(Scene* s) {
    for (size_t i = 0; i < s->images.size(); ++i) {
      Photo& p = s->images[i];
      const std::string path = JoinIndex("images", i);
      p.camera_index = s->FindCamera(p.camera);
      if (p.camera_index < 0) {
        return r_.FailValue(JoinKey(path, "camera"), Json(p.camera),
                            "no camera of that name (cameras: " + NameList(s->cameras) + ")");
      }
      p.light_index = s->FindLight(p.light);
      if (p.light_index < 0) {
        return r_.FailValue(JoinKey(path, "light"), Json(p.light),
                            "no light of that name (lights: " + NameList(s->lights) + ")");
      }
    }
    return true;
  }

  // ---- files ----

  std::string Resolve(const std::string& file) const { return ResolvePath(base_dir_, file); }

  // "<source>: <path> = "<file>": <message>"
  bool FailFile(const std::string& path, const std::string& file, const std::string& message) {
    return r_.FailValue(path, Json(file), message);
  }

  bool LoadAnyMesh(const std::string& path, const std::string& file, TriangleMesh* mesh) {
    std::string why;
    if (!LoadMesh(Resolve(file), mesh, &why)) return FailFile(path, file, why);
    if (mesh->num_triangles() == 0) {
      return FailFile(path, file, Resolve(file) + ": the mesh has no triangles");
    }
    return true;
  }

  // Teeth and gums bound media: closed, consistently oriented, normals outward.
  bool LoadClosedMesh(const std::string& path, const std::string& file, TriangleMesh* mesh) {
    if (!LoadAnyMesh(path, file, mesh)) return false;
    std::string why;
    if (!IsClosedAndConsistentlyOriented(*mesh, &why)) {
      return FailFile(path, file,
                      Resolve(file) + ": not a closed, consistently oriented mesh: " + why);
    }
    const double volume = SignedVolume(*mesh);
    if (!(volume > 0)) {
      return FailFile(path, file,
                      Resolve(file) + ": signed volume " + FormatFloat(volume) +
                          " is not positive (normals must face outward)");
    }
    return true;
  }

  bool LoadTexture(const std::string& path, const TriangleMesh& mesh, const std::string& mesh_file,
                   Surface* surface) {
    if (surface->texture_file.empty()) return true;
    const std::string& file = surface->texture_file;
    if (!mesh.has_uvs()) {
      return FailFile(
          path, file,
          "the mesh " + Resolve(mesh_file) + " has no UVs to map the absorption texture with");
    }
    Image image;
    std::string why;
    if (!ReadImage(Resolve(file), &image, &why)) return FailFile(path, file, why);
    AbsorptionTexture& tex = surface->texture;
    tex.width = image.width;
    tex.height = image.height;
    tex.texels.assign(static_cast<size_t>(image.width) * image.height, Rgb::Ones());
    for (int y = 0; y < image.height; ++y) {
      for (int x = 0; x < image.width; ++x) {
        Rgb& texel = tex.texels[static_cast<size_t>(y) * image.width + x];
        for (int c = 0; c < 3; ++c) {
          const float v = image.at(x, y, image.channels >= 3 ? c : 0);
          if (!std::isfinite(v) || !(v > 0.f) || v > 1.f) {
            surface->texture = AbsorptionTexture();
            return FailFile(path, file,
                            Resolve(file) + ": texel (" + std::to_string(x) + ", " +
                                std::to_string(y) + ") channel " + std::to_string(c) + " = " +
                                FormatFloat(v) + ": out of range (0, 1]");
          }
          texel[c] = v;
        }
      }
    }
    return true;
  }

  bool LoadTooth(const std::string& path, Tooth* t) {
    const std::string epath = JoinKey(path, "enamel_mesh");
    const std::string dpath = JoinKey(path, "dentin_mesh");
    if (!LoadClosedMesh(epath, t->enamel_mesh_file, &t->enamel_mesh) ||
        !LoadClosedMesh(dpath, t->dentin_mesh_file, &t->dentin_mesh)) {
      return false;
    }
    std::string why;
    if (!IsNestedInside(t->dentin_mesh, t->enamel_mesh, &why)) {
      return FailFile(dpath, t->dentin_mesh_file,
                      "the dentin of tooth " + Quote(t->name) + " (" +
                          Resolve(t->dentin_mesh_file) + ") is not inside its enamel (" +
                          Resolve(t->enamel_mesh_file) + "): " + why);
    }
    t->dentin_modes.assign(t->dentin_mode_files.size(), TriangleMesh());
    for (size_t k = 0; k < t->dentin_mode_files.size(); ++k) {
      const std::string mpath = JoinIndex(JoinKey(path, "dentin_modes"), k);
      const std::string& file = t->dentin_mode_files[k];
      TriangleMesh& mode = t->dentin_modes[k];
      if (!LoadAnyMesh(mpath, file, &mode)) return false;
      // The blend shape moves B0's vertices: a mode must be B0 with other positions.
      if (mode.num_vertices() != t->dentin_mesh.num_vertices()) {
        return FailFile(mpath, file,
                        Resolve(file) + " has " + std::to_string(mode.num_vertices()) +
                            " vertices, the dentin mesh " + Resolve(t->dentin_mesh_file) + " has " +
                            std::to_string(t->dentin_mesh.num_vertices()));
      }
      if (CanonicalTriangles(mode) != CanonicalTriangles(t->dentin_mesh)) {
        return FailFile(mpath, file,
                        Resolve(file) + ": its connectivity differs from that of the dentin mesh " +
                            Resolve(t->dentin_mesh_file) +
                            " (a mode must list the same vertices in the same order)");
      }
    }
    return LoadTexture(JoinKey(JoinKey(path, "surface"), "absorption_texture"), t->enamel_mesh,
                       t->enamel_mesh_file, &t->surface);
  }

  bool LoadGeometry(Scene* s) {
    for (size_t i = 0; i < s->teeth.size(); ++i) {
      if (!LoadTooth(JoinIndex("teeth", i), &s->teeth[i])) return false;
    }
    for (size_t i = 0; i < s->gums.size(); ++i) {
      Gums& g = s->gums[i];
      const std::string path = JoinIndex("gums", i);
      if (!LoadClosedMesh(JoinKey(path, "mesh"), g.mesh_file, &g.mesh) ||
          !LoadTexture(JoinKey(JoinKey(path, "surface"), "absorption_texture"), g.mesh, g.mesh_file,
                       &g.surface)) {
        return false;
      }
    }
    for (size_t i = 0; i < s->diffuse.size(); ++i) {
      DiffuseObject& d = s->diffuse[i];
      if (!LoadAnyMesh(JoinKey(JoinIndex("diffuse", i), "mesh"), d.mesh_file, &d.mesh)) {
        return false;
      }
    }
    return true;
  }

  // Reads an image that must have the camera's resolution and finite pixels.
  bool ReadCameraImage(const std::string& path, const std::string& file, const Camera& camera,
                       int check_channels, bool raw, Image* image) {
    std::string why;
    const bool ok =
        raw ? ReadImageRaw(Resolve(file), image, &why) : ReadImage(Resolve(file), image, &why);
    if (!ok) return FailFile(path, file, why);
    if (image->width != camera.width || image->height != camera.height) {
      return FailFile(path, file,
                      Resolve(file) + ": resolution " + Resolution(image->width, image->height) +
                          " differs from camera " + Quote(camera.name) + " (" +
                          Resolution(camera.width, camera.height) + ")");
    }
    if (image->channels < 1) return FailFile(path, file, Resolve(file) + ": no channels");
    const int channels = std::min(check_channels, image->channels);
    for (int y = 0; y < image->height; ++y) {
      for (int x = 0; x < image->width; ++x) {
        for (int c = 0; c < channels; ++c) {
          const float v = image->at(x, y, c);
          if (!std::isfinite(v)) {
            return FailFile(path, file,
                            Resolve(file) + ": pixel (" + std::to_string(x) + ", " +
                                std::to_string(y) + ") channel " + std::to_string(c) + " = " +
                                FormatFloat(v) + ": not finite");
          }
        }
      }
    }
    return true;
  }

  bool LoadPhotos(Scene* s) {
    for (size_t i = 0; i < s->images.size(); ++i) {
      Photo& p = s->images[i];
      const Camera& camera = s->cameras[p.camera_index];
      const std::string path = JoinIndex("images", i);
      p.image = Image();
      p.mask = Image();
      if (!p.file.empty()) {
        Image raw;
        if (!ReadCameraImage(JoinKey(path, "file"), p.file, camera, 3, false, &raw)) return false;
        // Negative values are legal: a dark-frame-subtracted photo has noise below zero.
        p.image = Image(raw.width, raw.height, 3);
        for (int y = 0; y < raw.height; ++y) {
          for (int x = 0; x < raw.width; ++x) {
            for (int c = 0; c < 3; ++c) {
              p.image.at(x, y, c) = raw.at(x, y, raw.channels >= 3 ? c : 0);
            }
          }
        }
      }
      if (!p.mask_file.empty()) {
        // A mask is a code, not a colour: no sRGB decoding (zero stays zero either way).
        Image raw;
        if (!ReadCameraImage(JoinKey(path, "mask"), p.mask_file, camera, 1, true, &raw)) {
          return false;
        }
        p.mask = Image(raw.width, raw.height, 1);
        for (int y = 0; y < raw.height; ++y) {
          for (int x = 0; x < raw.width; ++x) {
            p.mask.at(x, y, 0) = raw.at(x, y, 0) != 0.f ? 1.f : 0.f;
          }
        }
      }
    }
    return true;
  }

  JsonReader r_;
  std::string base_dir_;
  SceneLoadOptions options_;
};

Json RgbJson(const Rgb& c) { return Json::array({c[0], c[1], c[2]}); }

Json MediumJson(const Medium& m) {
  Json j = Json::object();
  j["sigma_t"] = RgbJson(m.sigma_t);
  j["albedo"] = RgbJson(m.albedo);
  Json phase = Json::object();
  phase["beta"] = RgbJson(m.phase.beta);
  phase["g1"] = RgbJson(m.phase.g1);
  phase["g2"] = RgbJson(m.phase.g2);
  j["phase"] = std::move(phase);
  return j;
}

Json SurfaceJson(const Surface& s) {
  Json j = Json::object();
  j["eta"] = s.eta;
  if (s.texture_file.empty()) {
    j["absorption"] = RgbJson(s.absorption);
  } else {
    j["absorption_texture"] = s.texture_file;
  }
  return j;
}

}  // namespace

bool ParseScene(const std::string& json_text, const std::string& source_name,
                const std::string& base_dir, const SceneLoadOptions& options, Scene* scene,
                std::string* error) {
  Json root;
  if (!ParseJsonText(json_text, source_name, &root, error)) return false;
  // Built aside so that a failure leaves *scene untouched.
  Scene s;
  s.base_dir = base_dir;
  SceneParser parser(source_name, base_dir, options);
  if (!parser.Parse(root, &s)) {
    *error = parser.error();
    return false;
  }
  *scene = std::move(s);
  return true;
}

bool LoadScene(const std::string& path, const SceneLoadOptions& options, Scene* scene,
               std::string* error) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    *error = path + ": is a directory, not a scene file";
    return false;
  }
  std::string text;
  if (!ReadFile(path, &text, error)) return false;
  std::string base_dir = std::filesystem::path(path).parent_path().string();
  if (base_dir.empty()) base_dir = ".";
  return ParseScene(text, path, base_dir, options, scene, error);
}

std::string SceneToJson(const Scene& scene) {
  Json root = Json::object();
  root["format"] = scene.format;
  root["units"] = scene.units;

  Json render = Json::object();
  render["max_depth"] = scene.render.max_depth;
  render["spp"] = scene.render.spp;
  render["seed"] = scene.render.seed;
  render["blend_scale"] = scene.render.blend_scale;
  root["render"] = std::move(render);

  Json cameras = Json::array();
  for (const Camera& c : scene.cameras) {
    Json j = Json::object();
    j["name"] = c.name;
    j["width"] = c.width;
    j["height"] = c.height;
    j["fx"] = c.fx;
    j["fy"] = c.fy;
    j["cx"] = c.cx;
    j["cy"] = c.cy;
    Json m = Json::array();
    for (int row = 0; row < 3; ++row) {
      Json r = Json::array();
      for (int col = 0; col < 4; ++col) r.push_back(c.world_to_camera(row, col));
      m.push_back(std::move(r));
    }
    j["world_to_camera"] = std::move(m);
    cameras.push_back(std::move(j));
  }
  root["cameras"] = std::move(cameras);

  Json lights = Json::array();
  for (const PointLight& l : scene.lights) {
    Json j = Json::object();
    j["name"] = l.name;
    j["position"] = Json::array({l.position.x(), l.position.y(), l.position.z()});
    j["intensity"] = RgbJson(l.intensity);
    lights.push_back(std::move(j));
  }
  root["lights"] = std::move(lights);

  Json teeth = Json::array();
  for (const Tooth& t : scene.teeth) {
    Json j = Json::object();
    j["name"] = t.name;
    j["enamel_mesh"] = t.enamel_mesh_file;
    j["dentin_mesh"] = t.dentin_mesh_file;
    if (!t.dentin_mode_files.empty()) j["dentin_modes"] = t.dentin_mode_files;
    j["dentin_weights"] =
        Json::array({t.dentin_weights.x(), t.dentin_weights.y(), t.dentin_weights.z()});
    j["enamel"] = MediumJson(t.enamel);
    j["dentin"] = MediumJson(t.dentin);
    j["surface"] = SurfaceJson(t.surface);
    teeth.push_back(std::move(j));
  }
  root["teeth"] = std::move(teeth);

  Json gums = Json::array();
  for (const Gums& g : scene.gums) {
    Json j = Json::object();
    j["name"] = g.name;
    j["mesh"] = g.mesh_file;
    j["medium"] = MediumJson(g.medium);
    j["surface"] = SurfaceJson(g.surface);
    gums.push_back(std::move(j));
  }
  root["gums"] = std::move(gums);

  Json diffuse = Json::array();
  for (const DiffuseObject& d : scene.diffuse) {
    Json j = Json::object();
    j["name"] = d.name;
    j["mesh"] = d.mesh_file;
    j["albedo"] = RgbJson(d.albedo);
    diffuse.push_back(std::move(j));
  }
  root["diffuse"] = std::move(diffuse);

  Json images = Json::array();
  for (const Photo& p : scene.images) {
    Json j = Json::object();
    j["camera"] = p.camera;
    j["light"] = p.light;
    j["file"] = p.file;
    if (!p.mask_file.empty()) j["mask"] = p.mask_file;
    images.push_back(std::move(j));
  }
  root["images"] = std::move(images);

  return root.dump(2) + "\n";
}

bool WriteScene(const std::string& path, const Scene& scene, std::string* error) {
  return WriteFileAtomic(path, SceneToJson(scene), error);
}

}  // namespace ivory
