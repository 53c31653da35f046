#include "data/scene_parameters.h"

#include <cassert>

namespace ivory {
namespace {

// The five RGB quantities of a medium, in MediumParameter order (const or not).
template <class M>
auto* MediumField(M* m, int p) {
  switch (static_cast<MediumParameter>(p)) {
    case MediumParameter::kSigmaT: return &m->sigma_t;
    case MediumParameter::kAlbedo: return &m->albedo;
    case MediumParameter::kBeta: return &m->phase.beta;
    case MediumParameter::kG1: return &m->phase.g1;
    case MediumParameter::kG2: break;
  }
  return &m->phase.g2;
}

int Texels(const Surface& s) { return s.texture.empty() ? 0 : s.texture.width * s.texture.height; }

template <class S, class F>
void ForEachSurfaceTriple(S* surface, int offset, F&& f) {
  if (surface->texture.empty()) {
    f(offset, &surface->absorption);
    return;
  }
  for (size_t i = 0; i < surface->texture.texels.size(); ++i) {
    f(offset + 3 * static_cast<int>(i), &surface->texture.texels[i]);
  }
}

// Visits every RGB triple of a (const or mutable) scene with its layout offset:
// f(offset, Rgb*) or f(offset, const Rgb*).
template <class SceneT, class F>
void ForEachTriple(SceneT* scene, const ParameterLayout& layout, F&& f) {
  for (size_t t = 0; t < scene->teeth.size(); ++t) {
    auto& tooth = scene->teeth[t];
    for (int p = 0; p < kMediumParameters; ++p) {
      const auto mp = static_cast<MediumParameter>(p);
      f(layout.ToothMedium(t, false, mp), MediumField(&tooth.enamel, p));
      f(layout.ToothMedium(t, true, mp), MediumField(&tooth.dentin, p));
    }
    ForEachSurfaceTriple(&tooth.surface, layout.ToothAbsorption(t), f);
  }
  for (size_t g = 0; g < scene->gums.size(); ++g) {
    auto& gums = scene->gums[g];
    for (int p = 0; p < kMediumParameters; ++p) {
      f(layout.GumsMedium(g, static_cast<MediumParameter>(p)), MediumField(&gums.medium, p));
    }
    ForEachSurfaceTriple(&gums.surface, layout.GumsAbsorption(g), f);
  }
  for (size_t d = 0; d < scene->diffuse.size(); ++d) {
    f(layout.DiffuseAlbedo(d), &scene->diffuse[d].albedo);
  }
}

std::vector<double> Slice3(const std::vector<double>& v, int offset) {
  return {v[offset], v[offset + 1], v[offset + 2]};
}

nlohmann::json MediumJson(const ParameterLayout& layout, const std::vector<double>& v,
                          int offset) {
  nlohmann::json m;
  m["sigma_t"] = Slice3(v, offset);
  m["albedo"] = Slice3(v, offset + 3);
  m["phase"] = {{"beta", Slice3(v, offset + 6)},
                {"g1", Slice3(v, offset + 9)},
                {"g2", Slice3(v, offset + 12)}};
  return m;
}

nlohmann::json SurfaceJson(const Surface& s, const std::vector<double>& v, int offset) {
  nlohmann::json j;
  if (s.texture.empty()) {
    j["absorption"] = Slice3(v, offset);
  } else {
    nlohmann::json texels = nlohmann::json::array();
    for (size_t i = 0; i < s.texture.texels.size(); ++i) {
      texels.push_back(Slice3(v, offset + 3 * static_cast<int>(i)));
    }
    j["absorption_texture"] = {{"width", s.texture.width},
                               {"height", s.texture.height},
                               {"texels", texels}};
  }
  return j;
}

}  // namespace

ParameterLayout LayoutOf(const Scene& scene) {
  LayoutDescription d;
  for (const Tooth& t : scene.teeth) d.teeth.push_back({t.name, Texels(t.surface)});
  for (const Gums& g : scene.gums) d.gums.push_back({g.name, Texels(g.surface)});
  for (const DiffuseObject& o : scene.diffuse) d.diffuse.push_back(o.name);
  return ParameterLayout(d);
}

std::vector<double> PackParameters(const Scene& scene, const ParameterLayout& layout) {
  std::vector<double> x(layout.size(), 0.0);
  ForEachTriple(&scene, layout, [&x](int offset, const Rgb* v) {
    for (int c = 0; c < 3; ++c) x[offset + c] = (*v)[c];
  });
  for (size_t t = 0; t < scene.teeth.size(); ++t) {
    for (int k = 0; k < 3; ++k) x[layout.ToothDentinWeights(t) + k] = scene.teeth[t].dentin_weights[k];
  }
  return x;
}

void UnpackParameters(const std::vector<double>& x, const ParameterLayout& layout, Scene* scene) {
  assert(static_cast<int>(x.size()) == layout.size());
  ForEachTriple(scene, layout, [&x](int offset, Rgb* v) {
    for (int c = 0; c < 3; ++c) (*v)[c] = x[offset + c];
  });
  for (size_t t = 0; t < scene->teeth.size(); ++t) {
    for (int k = 0; k < 3; ++k) scene->teeth[t].dentin_weights[k] = x[layout.ToothDentinWeights(t) + k];
  }
}

std::vector<double> ToUnconstrained(const std::vector<double>& physical,
                                    const ParameterLayout& layout) {
  std::vector<double> u(physical.size());
  for (size_t i = 0; i < u.size(); ++i) u[i] = ToUnconstrained(layout.kind(i), physical[i]);
  return u;
}

std::vector<double> ToPhysical(const std::vector<double>& u, const ParameterLayout& layout) {
  std::vector<double> x(u.size());
  for (size_t i = 0; i < u.size(); ++i) x[i] = ToPhysical(layout.kind(i), u[i]);
  return x;
}

std::vector<double> ChainToUnconstrained(const std::vector<double>& physical_gradient,
                                         const std::vector<double>& u,
                                         const ParameterLayout& layout) {
  std::vector<double> g(u.size());
  for (size_t i = 0; i < u.size(); ++i) {
    g[i] = physical_gradient[i] * PhysicalDerivative(layout.kind(i), u[i]);
  }
  return g;
}

nlohmann::json NestedParameterJson(const Scene& scene, const ParameterLayout& layout,
                                   const std::vector<double>& v) {
  nlohmann::json out;
  out["teeth"] = nlohmann::json::array();
  for (size_t t = 0; t < scene.teeth.size(); ++t) {
    nlohmann::json j;
    j["name"] = scene.teeth[t].name;
    j["enamel"] = MediumJson(layout, v, layout.ToothMedium(t, false, MediumParameter::kSigmaT));
    j["dentin"] = MediumJson(layout, v, layout.ToothMedium(t, true, MediumParameter::kSigmaT));
    j["dentin_weights"] = Slice3(v, layout.ToothDentinWeights(t));
    j["surface"] = SurfaceJson(scene.teeth[t].surface, v, layout.ToothAbsorption(t));
    out["teeth"].push_back(j);
  }
  out["gums"] = nlohmann::json::array();
  for (size_t g = 0; g < scene.gums.size(); ++g) {
    nlohmann::json j;
    j["name"] = scene.gums[g].name;
    j["medium"] = MediumJson(layout, v, layout.GumsMedium(g, MediumParameter::kSigmaT));
    j["surface"] = SurfaceJson(scene.gums[g].surface, v, layout.GumsAbsorption(g));
    out["gums"].push_back(j);
  }
  out["diffuse"] = nlohmann::json::array();
  for (size_t d = 0; d < scene.diffuse.size(); ++d) {
    out["diffuse"].push_back(
        {{"name", scene.diffuse[d].name}, {"albedo", Slice3(v, layout.DiffuseAlbedo(d))}});
  }
  return out;
}

}  // namespace ivory
