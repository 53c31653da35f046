#include "solver/minimizer_summary.h"

#include <sstream>

namespace ivory {

MinimizerSummary FinishSummary(const char* minimizer, MinimizerTermination why,
                               MinimizerSummary summary) {
  summary.termination = why;
  std::ostringstream m;
  m << minimizer << ": " << summary.iterations << " step(s)"
    << (why == MinimizerTermination::kCompleted         ? ", completed"
        : why == MinimizerTermination::kStoppedByCaller ? ", stopped by the caller"
                                                        : ": nothing to fit")
    << ", cost " << summary.first_cost << " -> " << summary.last_cost;
  if (summary.skipped > 0) m << ", " << summary.skipped << " non-finite step(s) skipped";
  summary.message = m.str();
  return summary;
}

}  // namespace ivory
