// Colours and every optical quantity are linear RGB triples, each channel independent
// (ARCHITECTURE.md §2).
#ifndef IVORY_MODEL_RGB_H_
#define IVORY_MODEL_RGB_H_

#include <Eigen/Core>

namespace ivory {

using Rgb = Eigen::Array3d;

}  // namespace ivory

#endif  // IVORY_MODEL_RGB_H_
