// Between a Scene and the flat parameter vector of model/parameter_layout.h: the layout of a
// scene, packing and unpacking physical values, and the nested JSON of a gradient (the
// `--dump_gradient` format of scene-format.md).
#ifndef IVORY_DATA_SCENE_PARAMETERS_H_
#define IVORY_DATA_SCENE_PARAMETERS_H_

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "data/scene.h"
#include "model/parameter_layout.h"

namespace ivory {

ParameterLayout LayoutOf(const Scene& scene);

// Physical values of every parameter, in layout order.
std::vector<double> PackParameters(const Scene& scene, const ParameterLayout& layout);

// Writes physical values back into the scene's media, surfaces, weights and albedos.
void UnpackParameters(const std::vector<double>& x, const ParameterLayout& layout, Scene* scene);

// Optimiser variables u = ToUnconstrained(kind, x) and back; chain rule for gradients.
std::vector<double> ToUnconstrained(const std::vector<double>& physical,
                                    const ParameterLayout& layout);
std::vector<double> ToPhysical(const std::vector<double>& u, const ParameterLayout& layout);
// d rho / d u_i = d rho / d x_i * d x_i / d u_i.
std::vector<double> ChainToUnconstrained(const std::vector<double>& physical_gradient,
                                         const std::vector<double>& u,
                                         const ParameterLayout& layout);

// {"teeth": [{"name": "11", "enamel": {"sigma_t": [...], ...}, "dentin_weights": [...],
//   "surface": {"absorption": [...]}}], "gums": [...], "diffuse": [...]}: one value per
// parameter (a gradient, or any per-parameter quantity), nested like the scene file.
nlohmann::json NestedParameterJson(const Scene& scene, const ParameterLayout& layout,
                                   const std::vector<double>& values);

}  // namespace ivory

#endif  // IVORY_DATA_SCENE_PARAMETERS_H_
