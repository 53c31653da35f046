// Colours and every optical quantity are linear RGB triples, each channel independent
// (ARCHITECTURE.md §2).
#ifndef IVORY_MODEL_RGB_H_
#define IVORY_MODEL_RGB_H_

#include <Eigen/Core>

namespace ivory {

using Rgb = Eigen::Array3d;

inline double MaxComponent(const Rgb& c) { return c.maxCoeff(); }
inline double Average(const Rgb& c) { return c.mean(); }

}  // namespace ivory

#endif  // IVORY_MODEL_RGB_H_
