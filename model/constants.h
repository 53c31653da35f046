// Mathematical constants shared by every module (one definition of π, issue 15).
#ifndef IVORY_MODEL_CONSTANTS_H_
#define IVORY_MODEL_CONSTANTS_H_

namespace ivory {

inline constexpr double kPi = 3.14159265358979323846;

}  // namespace ivory

#endif  // IVORY_MODEL_CONSTANTS_H_
