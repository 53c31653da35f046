// Why a stochastic minimiser (Adam, Gauss–Newton) returned, as Ceres' Solver::Summary says why
// a solve ended: callers read the reason instead of inferring it from their hooks' side effects.
#ifndef IVORY_SOLVER_MINIMIZER_SUMMARY_H_
#define IVORY_SOLVER_MINIMIZER_SUMMARY_H_

#include <string>

namespace ivory {

enum class MinimizerTermination {
  kCompleted,        // max_iterations steps in all; the iterate average (if any) applied
  kStoppedByCaller,  // after_step returned false; the last iterate is in the blocks
  kNothingToFit,     // no active scalar: nothing moved
};

struct MinimizerSummary {
  MinimizerTermination termination = MinimizerTermination::kCompleted;
  int iterations = 0;  // steps taken by this call (a resumed run counts only its own)
  int skipped = 0;     // steps with a non-finite cost or gradient (no step taken)
  double first_cost = 0, last_cost = 0;  // at the first and last step of this call
  std::string message;                   // one line, for the log
};

// Sets `termination` and writes `message` ("Adam: 12 step(s), completed, cost a -> b"); returns
// the summary, for a minimiser's return statements.
MinimizerSummary FinishSummary(const char* minimizer, MinimizerTermination why,
                               MinimizerSummary summary);

}  // namespace ivory

#endif  // IVORY_SOLVER_MINIMIZER_SUMMARY_H_
