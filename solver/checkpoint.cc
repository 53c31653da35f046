#include "solver/checkpoint.h"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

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

namespace {

// nlohmann's get<int>() converts a float such as 4.4e33 to int, which is undefined behaviour
// (solver_files_fuzzer found it): every integer of the state is read through these, which refuse
// what is not an integer in int's range.
struct BadInteger : std::runtime_error {
  using std::runtime_error::runtime_error;
};

int IntegerAt(const nlohmann::json& j, const char* key) {
  const nlohmann::json& v = j.at(key);
  if (v.is_number_unsigned()) {
    if (v.get<uint64_t>() <= static_cast<uint64_t>(std::numeric_limits<int>::max())) {
      return static_cast<int>(v.get<uint64_t>());
    }
  } else if (v.is_number_integer()) {
    const int64_t i = v.get<int64_t>();
    if (i >= std::numeric_limits<int>::min() && i <= std::numeric_limits<int>::max()) {
      return static_cast<int>(i);
    }
  }
  throw BadInteger(std::string(key) + ": expected an integer in [" +
                   std::to_string(std::numeric_limits<int>::min()) + ", " +
                   std::to_string(std::numeric_limits<int>::max()) + "], got " + v.dump());
}

// Absent keys (states written before the key existed) give `fallback`.
int IntegerValue(const nlohmann::json& j, const char* key, int fallback) {
  return j.contains(key) ? IntegerAt(j, key) : fallback;
}

nlohmann::json DivergenceJson(const DivergenceState& d) {
  return {{"has_best", d.has_best}, {"best_loss", d.best_loss}, {"best", d.best},
          {"recent", d.recent},     {"reverts", d.reverts},     {"damping", d.damping}};
}

// Absent in states written before divergence detection existed: a fresh monitor.
DivergenceState DivergenceFromJson(const nlohmann::json& parent) {
  DivergenceState d;
  if (!parent.contains("divergence")) return d;
  const nlohmann::json& j = parent.at("divergence");
  d.has_best = j.at("has_best").get<bool>();
  d.best_loss = j.at("best_loss").get<double>();
  d.best = j.at("best").get<std::vector<double>>();
  d.recent = j.at("recent").get<std::vector<double>>();
  d.reverts = IntegerAt(j, "reverts");
  d.damping = j.at("damping").get<double>();
  return d;
}

bool DivergenceFinite(const DivergenceState& d) {
  return std::isfinite(d.best_loss) && std::isfinite(d.damping) && AllFinite(d.best) &&
         AllFinite(d.recent);
}

}  // namespace

bool WriteSolverState(const std::string& path, const SolverState& state, std::string* error) {
  if (!AllFinite(state.u) || !AllFinite(state.adam.m) || !AllFinite(state.adam.v) ||
      !AllFinite(state.adam.average) || !AllFinite(state.gauss_newton.information) ||
      !AllFinite(state.gauss_newton.average) || !AllFinite(state.gauss_newton.information_at) ||
      !std::isfinite(state.gauss_newton.trust) || !DivergenceFinite(state.adam.divergence) ||
      !DivergenceFinite(state.gauss_newton.divergence)) {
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
               {"average", state.adam.average},
               {"moments_since", state.adam.moments_since},
               {"divergence", DivergenceJson(state.adam.divergence)}};
  j["gauss_newton"] = {{"iteration", state.gauss_newton.iteration},
                       {"information", state.gauss_newton.information},
                       {"averaged", state.gauss_newton.averaged},
                       {"average", state.gauss_newton.average},
                       {"information_at", state.gauss_newton.information_at},
                       {"estimated_iteration", state.gauss_newton.estimated_iteration},
                       {"estimates", state.gauss_newton.estimates},
                       {"trust", state.gauss_newton.trust},
                       {"rejected", state.gauss_newton.rejected},
                       {"divergence", DivergenceJson(state.gauss_newton.divergence)}};
  return WriteFileAtomic(path, j.dump(1) + "\n", error);
}

bool ReadSolverState(const std::string& path, SolverState* state, std::string* error) {
  std::string text;
  if (!ReadFile(path, &text, error)) return false;
  return ParseSolverState(text, path, state, error);
}

bool ParseSolverState(const std::string& text, const std::string& path, SolverState* state,
                      std::string* error) {
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    if (j.at("format") != "ivory.solver_state/1") {
      *error = path + ": format: expected \"ivory.solver_state/1\"";
      return false;
    }
    SolverState s;
    s.optimizer = j.at("optimizer").get<std::string>();
    s.stage = IntegerAt(j, "stage");
    s.iteration = IntegerAt(j, "iteration");
    s.stage_iteration = IntegerAt(j, "stage_iteration");
    s.seconds = j.at("seconds").get<double>();
    s.u = j.at("u").get<std::vector<double>>();
    s.adam.iteration = IntegerAt(j.at("adam"), "iteration");
    s.adam.m = j.at("adam").at("m").get<std::vector<double>>();
    s.adam.v = j.at("adam").at("v").get<std::vector<double>>();
    // Absent in states written before iterate averaging existed.
    s.adam.averaged = IntegerValue(j.at("adam"), "averaged", 0);
    s.adam.average = j.at("adam").value("average", std::vector<double>());
    // Absent in states written before the safeguards (issue 14).
    s.adam.moments_since = IntegerValue(j.at("adam"), "moments_since", 0);
    s.adam.divergence = DivergenceFromJson(j.at("adam"));
    // Absent in states written before the Gauss–Newton minimiser existed.
    if (j.contains("gauss_newton")) {
      const nlohmann::json& gn = j.at("gauss_newton");
      s.gauss_newton.iteration = IntegerAt(gn, "iteration");
      // States written before the matrix was kept in physical values stored it in u, as
      // "hessian": such a state estimates it again.
      s.gauss_newton.information = gn.value("information", std::vector<double>());
      s.gauss_newton.averaged = IntegerAt(gn, "averaged");
      s.gauss_newton.average = gn.at("average").get<std::vector<double>>();
      s.gauss_newton.information_at = gn.value("information_at", std::vector<double>());
      s.gauss_newton.estimated_iteration = IntegerValue(gn, "estimated_iteration", 0);
      s.gauss_newton.estimates = IntegerValue(gn, "estimates", 0);
      s.gauss_newton.trust = gn.value("trust", 1.0);
      s.gauss_newton.rejected = IntegerValue(gn, "rejected", 0);
      s.gauss_newton.divergence = DivergenceFromJson(gn);
    }
    // What the minimisers would otherwise CHECK on: a hand-edited or damaged state is refused
    // here, with its key.
    auto bad = [&](const char* key) {
      *error = path + ": " + key + ": out of range or inconsistent";
      return false;
    };
    if (s.stage < 0) return bad("stage");
    if (s.iteration < 0 || s.stage_iteration < 0 || s.stage_iteration > s.iteration) {
      return bad("iteration");
    }
    if (!(s.seconds >= 0)) return bad("seconds");
    if (s.adam.iteration < 0 || s.adam.averaged < 0 || s.adam.m.size() != s.adam.v.size() ||
        s.adam.moments_since < 0 || s.adam.moments_since > s.adam.iteration) {
      return bad("adam");
    }
    const GaussNewtonState& gn = s.gauss_newton;
    if (gn.iteration < 0 || gn.averaged < 0 || gn.estimates < 0 || gn.rejected < 0 ||
        !(gn.trust > 0 && gn.trust <= 1)) {
      return bad("gauss_newton");
    }
    const size_t n = gn.information_at.size();
    if (!gn.information.empty() && n != 0 && gn.information.size() != n * n) {
      return bad("gauss_newton.information");
    }
    const DivergenceState* const monitors[] = {&s.adam.divergence, &gn.divergence};
    for (const DivergenceState* d : monitors) {
      if (!(d->damping > 0 && d->damping <= 1) || d->reverts < 0) return bad("divergence");
    }
    *state = std::move(s);
    return true;
  } catch (const nlohmann::json::exception& e) {
    *error = path + ": not a valid solver state: " + e.what();
    return false;
  } catch (const BadInteger& e) {
    *error = path + ": " + e.what();
    return false;
  }
}

}  // namespace ivory
