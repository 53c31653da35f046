#include "solver/checkpoint.h"

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "data/file_util.h"
#include "data/scene_parameters.h"

namespace ivory {
namespace {

// `file` (relative to `from_dir`, or absolute) as a path relative to `to_dir`.
std::string Rebase(const std::string& file, const std::string& from_dir,
                   const std::string& to_dir) {
  if (file.empty()) return file;
  namespace fs = std::filesystem;
  const fs::path absolute = fs::absolute(ResolvePath(from_dir, file)).lexically_normal();
  return absolute.lexically_relative(fs::absolute(to_dir).lexically_normal()).string();
}

bool AllFinite(const std::vector<double>& v) {
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

}  // namespace

bool WriteFitScene(const std::string& dir, const Scene& scene, const ParameterLayout& layout,
                   const std::vector<double>& physical, std::string* error) {
  if (!AllFinite(physical)) {
    *error = "refusing to write non-finite parameters to " + dir + "/fit.json";
    return false;
  }
  Scene fit = scene;
  UnpackParameters(physical, layout, &fit);
  const std::string& from = scene.base_dir;
  for (Tooth& t : fit.teeth) {
    t.enamel_mesh_file = Rebase(t.enamel_mesh_file, from, dir);
    t.dentin_mesh_file = Rebase(t.dentin_mesh_file, from, dir);
    for (std::string& m : t.dentin_mode_files) m = Rebase(m, from, dir);
  }
  for (Gums& g : fit.gums) g.mesh_file = Rebase(g.mesh_file, from, dir);
  for (DiffuseObject& d : fit.diffuse) d.mesh_file = Rebase(d.mesh_file, from, dir);
  for (Photo& p : fit.images) {
    p.file = Rebase(p.file, from, dir);
    p.mask_file = Rebase(p.mask_file, from, dir);
  }
  // Fitted textures are new files beside the fit.
  auto write_texture = [&](Surface* s, const std::string& name) {
    if (s->texture.empty()) return true;
    Image image(s->texture.width, s->texture.height, 3);
    for (size_t i = 0; i < s->texture.texels.size(); ++i) {
      for (int c = 0; c < 3; ++c)
        image.pixels[3 * i + c] = static_cast<float>(s->texture.texels[i][c]);
    }
    if (!MakeDirectories(dir + "/textures", error)) return false;
    s->texture_file = "textures/" + name + "_absorption.exr";
    return WriteExr(dir + "/" + s->texture_file, image, error);
  };
  for (Tooth& t : fit.teeth) {
    if (!write_texture(&t.surface, t.name)) return false;
  }
  for (Gums& g : fit.gums) {
    if (!write_texture(&g.surface, g.name)) return false;
  }
  fit.base_dir = dir;
  return WriteScene(dir + "/fit.json", fit, error);
}

bool WriteSolverState(const std::string& path, const SolverState& state, std::string* error) {
  if (!AllFinite(state.u) || !AllFinite(state.adam.m) || !AllFinite(state.adam.v) ||
      !AllFinite(state.adam.average) || !AllFinite(state.gauss_newton.information) ||
      !AllFinite(state.gauss_newton.average)) {
    *error = "refusing to write a non-finite solver state to " + path;
    return false;
  }
  nlohmann::json j;
  j["format"] = "ivory.solver_state/1";
  j["optimizer"] = state.optimizer;
  j["stage"] = state.stage;
  j["iteration"] = state.iteration;
  j["stage_iteration"] = state.stage_iteration;
  j["seconds"] = state.seconds;
  j["u"] = state.u;  // nlohmann writes the shortest round-trip representation of each double
  j["adam"] = {{"iteration", state.adam.iteration},
               {"m", state.adam.m},
               {"v", state.adam.v},
               {"averaged", state.adam.averaged},
               {"average", state.adam.average}};
  j["gauss_newton"] = {{"iteration", state.gauss_newton.iteration},
                       {"information", state.gauss_newton.information},
                       {"averaged", state.gauss_newton.averaged},
                       {"average", state.gauss_newton.average}};
  return WriteFileAtomic(path, j.dump(1) + "\n", error);
}

bool ReadSolverState(const std::string& path, SolverState* state, std::string* error) {
  std::string text;
  if (!ReadFile(path, &text, error)) return false;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    if (j.at("format") != "ivory.solver_state/1") {
      *error = path + ": format: expected \"ivory.solver_state/1\"";
      return false;
    }
    SolverState s;
    s.optimizer = j.at("optimizer").get<std::string>();
    s.stage = j.at("stage").get<int>();
    s.iteration = j.at("iteration").get<int>();
    s.stage_iteration = j.at("stage_iteration").get<int>();
    s.seconds = j.at("seconds").get<double>();
    s.u = j.at("u").get<std::vector<double>>();
    s.adam.iteration = j.at("adam").at("iteration").get<int>();
    s.adam.m = j.at("adam").at("m").get<std::vector<double>>();
    s.adam.v = j.at("adam").at("v").get<std::vector<double>>();
    // Absent in states written before iterate averaging existed.
    s.adam.averaged = j.at("adam").value("averaged", 0);
    s.adam.average = j.at("adam").value("average", std::vector<double>());
    // Absent in states written before the Gauss–Newton minimiser existed.
    if (j.contains("gauss_newton")) {
      const nlohmann::json& gn = j.at("gauss_newton");
      s.gauss_newton.iteration = gn.at("iteration").get<int>();
      // States written before the matrix was kept in physical values stored it in u, as
      // "hessian": such a state estimates it again.
      s.gauss_newton.information = gn.value("information", std::vector<double>());
      s.gauss_newton.averaged = gn.at("averaged").get<int>();
      s.gauss_newton.average = gn.at("average").get<std::vector<double>>();
    }
    *state = std::move(s);
    return true;
  } catch (const nlohmann::json::exception& e) {
    *error = path + ": not a valid solver state: " + e.what();
    return false;
  }
}

}  // namespace ivory
