// What a solve leaves in its folder and how it resumes: DIR/fit.json (the input scene with the
// parameters replaced, paths rebased onto DIR, so it renders and solves from there) and
// DIR/solver_state.json (iteration, stage, unconstrained variables and Adam moments at full
// precision). Both are written atomically; a kill loses at most the steps since the last one.
#ifndef IVORY_SOLVER_CHECKPOINT_H_
#define IVORY_SOLVER_CHECKPOINT_H_

#include <string>
#include <vector>

#include "data/scene.h"
#include "model/parameter_layout.h"
#include "solver/adam_minimizer.h"
#include "solver/gauss_newton_minimizer.h"

namespace ivory {

struct SolverState {
  std::string optimizer;          // adam, gauss_newton, lbfgs, ncg, bfgs
  int stage = 0;                  // index into the schedule
  int iteration = 0;              // iterations completed (over all stages)
  int stage_iteration = 0;        // iterations completed in the current stage
  double seconds = 0;             // wall time spent so far
  std::vector<double> u;          // unconstrained variables, layout order
  AdamState adam;                 // moments of the current stage (Adam only)
  GaussNewtonState gauss_newton;  // H and tail average of the current stage (Gauss–Newton only)
};

// `scene` is the scene as loaded (its base_dir and file names); `physical` the values to write.
// Textures being fitted are written beside fit.json (DIR/textures/*.exr).
bool WriteFitScene(const std::string& dir, const Scene& scene, const ParameterLayout& layout,
                   const std::vector<double>& physical, std::string* error);

bool WriteSolverState(const std::string& path, const SolverState& state, std::string* error);
bool ReadSolverState(const std::string& path, SolverState* state, std::string* error);
// The same from the file's text (`path` names it in messages).
bool ParseSolverState(const std::string& text, const std::string& path, SolverState* state,
                      std::string* error);

}  // namespace ivory

#endif  // IVORY_SOLVER_CHECKPOINT_H_
