#include "data/gltf_export.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>

#include "data/export_geometry.h"

namespace ivory {
namespace {

using nlohmann::json;

constexpr double kMetresPerMm = 1e-3;
constexpr int kFloat = 5126, kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

class GltfBuilder {
 public:
  explicit GltfBuilder(const std::string& bin_name) : bin_name_(bin_name) {
    doc_["asset"] = {{"version", "2.0"}, {"generator", "ivory_export"}};
    doc_["extensionsUsed"] = {"KHR_materials_transmission", "KHR_materials_ior",
                              "KHR_materials_volume"};
    for (const char* key : {"nodes", "meshes", "materials", "accessors", "bufferViews",
                            "cameras"}) {
      doc_[key] = json::array();
    }
  }

  // A mesh node with one triangle primitive; positions in mm.
  void AddMesh(const std::string& name, const std::vector<Eigen::Vector3d>& positions,
               const std::vector<Eigen::Vector3i>& triangles, int material) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
    std::vector<float> p;
    for (const Eigen::Vector3d& v : positions) {
      for (int i = 0; i < 3; ++i) {
        const float x = static_cast<float>(v[i] * kMetresPerMm);
        p.push_back(x);
        lo[i] = std::min<double>(lo[i], x);
        hi[i] = std::max<double>(hi[i], x);
      }
    }
    std::vector<uint32_t> idx;
    for (const Eigen::Vector3i& t : triangles) {
      for (int i = 0; i < 3; ++i) idx.push_back(static_cast<uint32_t>(t[i]));
    }
    const int pos_view = AddView(p.data(), p.size() * sizeof(float), kArrayBuffer);
    const int idx_view = AddView(idx.data(), idx.size() * sizeof(uint32_t), kElementArrayBuffer);
    const int pos_acc = Accessor(pos_view, kFloat, positions.size(), "VEC3");
    doc_["accessors"][pos_acc]["min"] = {lo[0], lo[1], lo[2]};
    doc_["accessors"][pos_acc]["max"] = {hi[0], hi[1], hi[2]};
    const int idx_acc = Accessor(idx_view, kUnsignedInt, idx.size(), "SCALAR");
    json primitive = {{"attributes", {{"POSITION", pos_acc}}}, {"indices", idx_acc},
                      {"material", material}, {"mode", 4}};
    doc_["meshes"].push_back({{"name", name}, {"primitives", json::array({primitive})}});
    doc_["nodes"].push_back({{"name", name}, {"mesh", doc_["meshes"].size() - 1}});
  }

  int AddMaterial(json material) {
    doc_["materials"].push_back(std::move(material));
    return static_cast<int>(doc_["materials"].size()) - 1;
  }

  void AddCamera(const Camera& c) {
    // glTF cameras look down −Z with +Y up: camera-to-world = [Rᵀ diag(1, −1, −1) | centre].
    const Eigen::Matrix3d r = c.world_to_camera.leftCols<3>();
    const Eigen::Vector3d centre = -r.transpose() * c.world_to_camera.col(3) * kMetresPerMm;
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = r.transpose() * Eigen::Vector3d(1, -1, -1).asDiagonal();
    m.topRightCorner<3, 1>() = centre;
    json matrix = json::array();
    for (int col = 0; col < 4; ++col) {
      for (int row = 0; row < 4; ++row) matrix.push_back(m(row, col));  // column-major
    }
    doc_["cameras"].push_back(
        {{"name", c.name},
         {"type", "perspective"},
         {"perspective",
          {{"yfov", 2 * std::atan(c.height / (2 * c.fy))},
           {"aspectRatio", (c.width * c.fy) / (c.height * c.fx)},
           {"znear", 1e-3}}}});
    doc_["nodes"].push_back(
        {{"name", c.name}, {"camera", doc_["cameras"].size() - 1}, {"matrix", matrix}});
  }

  void Finish(GltfExport* out) {
    json nodes = json::array();
    for (size_t i = 0; i < doc_["nodes"].size(); ++i) nodes.push_back(i);
    doc_["scenes"] = json::array({{{"nodes", nodes}}});
    doc_["scene"] = 0;
    doc_["buffers"] = json::array({{{"uri", bin_name_}, {"byteLength", bin_.size()}}});
    if (doc_["cameras"].empty()) doc_.erase("cameras");
    out->json = doc_.dump(1);
    out->bin = bin_;
  }

 private:
  int AddView(const void* data, size_t bytes, int target) {
    while (bin_.size() % 4) bin_.push_back('\0');
    const size_t offset = bin_.size();
    bin_.append(static_cast<const char*>(data), bytes);
    doc_["bufferViews"].push_back(
        {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes}, {"target", target}});
    return static_cast<int>(doc_["bufferViews"].size()) - 1;
  }

  int Accessor(int view, int component, size_t count, const char* type) {
    doc_["accessors"].push_back(
        {{"bufferView", view}, {"componentType", component}, {"count", count}, {"type", type}});
    return static_cast<int>(doc_["accessors"].size()) - 1;
  }

  std::string bin_name_;
  json doc_;
  std::string bin_;
};

// The smallest extent of a mesh's bounding box, m: the volume's thickness for rasterisers.
double Thickness(const std::vector<Eigen::Vector3d>& positions) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const Eigen::Vector3d& p : positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return (hi - lo).minCoeff() * kMetresPerMm;
}

json MediumMaterial(const std::string& name, const Medium& m, const Rgb& tint, double ior,
                    double thickness_m) {
  json volume = {{"thicknessFactor", thickness_m}};
  const Rgb sigma = EffectiveTransportCoefficient(m);
  const double lowest = sigma.minCoeff();
  if (lowest > 0) {
    // attenuationColor^(x / d) = exp(−σ x): d = 1/σ_min (in m), colour = exp(−σ / σ_min).
    const Rgb colour = (-sigma / lowest).exp();
    volume["attenuationDistance"] = 1.0 / (lowest / kMetresPerMm);
    volume["attenuationColor"] = {colour[0], colour[1], colour[2]};
  }
  return {{"name", name},
          {"pbrMetallicRoughness",
           {{"baseColorFactor", {tint[0], tint[1], tint[2], 1.0}},
            {"metallicFactor", 0.0},
            {"roughnessFactor", 0.0}}},
          {"extensions",
           {{"KHR_materials_transmission", {{"transmissionFactor", 1.0}}},
            {"KHR_materials_ior", {{"ior", ior}}},
            {"KHR_materials_volume", volume}}}};
}

}  // namespace

Rgb EffectiveTransportCoefficient(const Medium& m) {
  const Rgb sigma_s = m.albedo * m.sigma_t;
  const Rgb sigma_a = (1 - m.albedo) * m.sigma_t;
  const Rgb mean_cosine = m.phase.beta * m.phase.g1 + (1 - m.phase.beta) * m.phase.g2;
  return (3 * sigma_a * (sigma_a + sigma_s * (1 - mean_cosine))).sqrt();
}

GltfExport ExportGltf(const Scene& scene, const std::string& bin_name) {
  GltfExport out;
  GltfBuilder b(bin_name);
  out.warnings.push_back(
      "glTF volumes attenuate and do not scatter: each medium gets the attenuation of its "
      "effective transport coefficient sqrt(3 σa (σa + σs (1 − g)))");
  for (const Tooth& t : scene.teeth) {
    std::vector<Eigen::Vector3d> dentin;
    std::string error;
    if (!DentinAtWeights(t, &dentin, &error)) {
      out.warnings.push_back(t.name + ": dentin modes not applied: " + error);
    }
    const int enamel =
        b.AddMaterial(MediumMaterial(t.name + "_enamel", t.enamel, MeanAbsorption(t.surface),
                                     t.surface.eta, Thickness(t.enamel_mesh.positions)));
    // Index-matched: IOR 1, no tint (glTF has no interface between two volumes).
    const int dentin_material = b.AddMaterial(
        MediumMaterial(t.name + "_dentin", t.dentin, Rgb::Ones(), 1.0, Thickness(dentin)));
    b.AddMesh(t.name + "_enamel", t.enamel_mesh.positions, t.enamel_mesh.triangles, enamel);
    b.AddMesh(t.name + "_dentin", dentin, t.dentin_mesh.triangles, dentin_material);
    if (!t.surface.texture_file.empty()) {
      out.warnings.push_back(t.name + ": the absorption texture is exported as its mean");
    }
  }
  for (const Gums& g : scene.gums) {
    const int m = b.AddMaterial(MediumMaterial(g.name, g.medium, MeanAbsorption(g.surface),
                                               g.surface.eta, Thickness(g.mesh.positions)));
    b.AddMesh(g.name, g.mesh.positions, g.mesh.triangles, m);
  }
  for (const DiffuseObject& d : scene.diffuse) {
    const int m = b.AddMaterial({{"name", d.name},
                                 {"pbrMetallicRoughness",
                                  {{"baseColorFactor", {d.albedo[0], d.albedo[1], d.albedo[2], 1.0}},
                                   {"metallicFactor", 0.0},
                                   {"roughnessFactor", 1.0}}}});
    b.AddMesh(d.name, d.mesh.positions, d.mesh.triangles, m);
  }
  bool off_centre = false;
  for (const Camera& c : scene.cameras) {
    b.AddCamera(c);
    // Half a pixel is below what a viewer of the export would notice.
    off_centre |= std::abs(c.cx - 0.5 * c.width) > 0.5 || std::abs(c.cy - 0.5 * c.height) > 0.5;
  }
  if (off_centre) {
    out.warnings.push_back(
        "glTF cameras are centred: principal points more than half a pixel off centre are "
        "dropped");
  }
  b.Finish(&out);
  return out;
}

}  // namespace ivory
