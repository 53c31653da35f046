#include "solver/divergence_monitor.h"

#include <cmath>

namespace ivory {

bool ObserveMonitoredLoss(const DivergenceOptions& options, double loss, double standard_error,
                          const std::vector<double>& point, DivergenceState* state) {
  if (!std::isfinite(loss) || options.patience <= 0) return false;
  if (!state->has_best || loss < state->best_loss) {
    state->has_best = true;
    state->best_loss = loss;
    state->best = point;
    state->recent.clear();
    return false;
  }
  state->recent.push_back(loss);
  if (static_cast<int>(state->recent.size()) > options.patience) {
    state->recent.erase(state->recent.begin());
  }
  if (static_cast<int>(state->recent.size()) < options.patience) return false;
  double mean = 0;
  for (double v : state->recent) mean += v / state->recent.size();
  const double rise = mean - state->best_loss;
  if (rise <= options.margin * state->best_loss || rise <= options.sds * standard_error) {
    return false;
  }
  state->recent.clear();
  state->damping *= options.damping;
  ++state->reverts;
  return true;
}

}  // namespace ivory
