// The stages of a fit: which parameter groups each stage frees, and for how many iterations.
#ifndef IVORY_SOLVER_FIT_SCHEDULE_H_
#define IVORY_SOLVER_FIT_SCHEDULE_H_

#include <vector>

#include "solver/photo_problem.h"

namespace ivory {

struct FitStage {
  FitGroups groups;
  int iterations = 0;
};

// The paper's Fig. 9 progression (`ivory_solve --staged`): the enamel alone, then with the
// dentin and its shape, then every group of `groups` (the surface, gums, cavity albedo and the
// phase functions join only there: the phase trades against σt and albedo along the similarity
// relation, so it is freed once they are near; bench/RESULTS.md run 7 measures what that buys,
// case by case). Each stage is the previous one's groups plus its own, limited to `groups`; a
// stage that would free nothing new is dropped, and `iterations` is split evenly over the stages
// left (the first ones take the remainder).
std::vector<FitStage> PaperSchedule(const FitGroups& groups, int iterations);

}  // namespace ivory

#endif  // IVORY_SOLVER_FIT_SCHEDULE_H_
