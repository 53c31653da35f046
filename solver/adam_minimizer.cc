#include "solver/adam_minimizer.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "render/path_sampler.h"

namespace ivory {

AdamMinimizer::AdamMinimizer(ceres::Problem* problem, std::vector<double*> blocks,
                             std::vector<ceres::ResidualBlockId> residuals,
                             const AdamOptions& options)
    : problem_(problem),
      blocks_(std::move(blocks)),
      residuals_(std::move(residuals)),
      options_(options) {
  for (double* b : blocks_) {
    sizes_.push_back(problem_->ParameterBlockSize(b));
    num_scalars_ += sizes_.back();
  }
  CHECK(options_.scale.empty() || static_cast<int>(options_.scale.size()) == num_scalars_)
      << "AdamOptions::scale must have one entry per free scalar";
}

std::vector<ceres::ResidualBlockId> AdamMinimizer::DrawBatch(int iteration) const {
  const int n = static_cast<int>(residuals_.size());
  if (options_.minibatch <= 0 || options_.minibatch >= n) return residuals_;
  // A deterministic shuffle keyed by (seed, iteration): resumed runs draw the same batches.
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  uint64_t state = MixBits(options_.seed ^ MixBits(static_cast<uint64_t>(iteration) + 1));
  for (int i = n - 1; i > 0; --i) {
    state = MixBits(state);
    std::swap(order[i], order[state % (i + 1)]);
  }
  std::vector<ceres::ResidualBlockId> batch;
  for (int i = 0; i < options_.minibatch; ++i) batch.push_back(residuals_[order[i]]);
  return batch;
}

int FirstAveragedIteration(double average_tail, int max_iterations) {
  if (average_tail <= 0) return max_iterations;
  const int tail = std::max(1, static_cast<int>(std::lround(average_tail * max_iterations)));
  return std::max(0, max_iterations - tail);
}

int AdamMinimizer::FirstAveragedStep() const {
  return FirstAveragedIteration(options_.average_tail, options_.max_iterations);
}

MinimizerSummary AdamMinimizer::Minimize(AdamState* state) {
  MinimizerSummary summary;
  auto finish = [&](MinimizerTermination why) { return FinishSummary("Adam", why, summary); };
  if (state->m.empty()) state->m.assign(num_scalars_, 0.0);
  if (state->v.empty()) state->v.assign(num_scalars_, 0.0);
  CHECK_EQ(static_cast<int>(state->m.size()), num_scalars_);
  // A run extended to more iterations than it was started with averages a different tail:
  // an average begun elsewhere is dropped.
  // (A revert restarts the average later in the tail.)
  if (state->averaged > 0 && state->iteration - state->averaged < FirstAveragedStep()) {
    state->averaged = 0;
    state->average.clear();
  }
  auto current = [&] {
    std::vector<double> x;
    for (size_t b = 0; b < blocks_.size(); ++b) x.insert(x.end(), blocks_[b], blocks_[b] + sizes_[b]);
    return x;
  };
  while (state->iteration < options_.max_iterations) {
    const int t = state->iteration;
    if (before_evaluation) before_evaluation(t);
    bool reverted = false;
    // ---- Divergence: back to the best monitored iterate, with a damped learning rate and the
    // moments cleared (they point the way the run diverged).
    const MonitoredLoss monitored = monitored_loss ? monitored_loss() : MonitoredLoss{NAN, 0};
    if (ObserveMonitoredLoss(options_.divergence, monitored.loss, monitored.standard_error,
                             current(), &state->divergence)) {
      const std::vector<double>& best = state->divergence.best;
      CHECK_EQ(static_cast<int>(best.size()), num_scalars_);
      int i = 0;
      for (size_t b = 0; b < blocks_.size(); ++b) {
        for (int k = 0; k < sizes_[b]; ++k, ++i) blocks_[b][k] = best[i];
      }
      state->m.assign(num_scalars_, 0.0);
      state->v.assign(num_scalars_, 0.0);
      state->moments_since = t;
      state->averaged = 0;
      state->average.clear();
      reverted = true;
      LOG(WARNING) << "Adam iteration " << t << ": the monitored loss rose "
                   << options_.divergence.patience << " evaluations running; back to the best"
                   << " iterate (loss " << state->divergence.best_loss
                   << "), learning rate damped to " << state->divergence.damping << "x";
    }
    const std::vector<ceres::ResidualBlockId> batch = DrawBatch(t);
    if (before_batch_evaluation) before_batch_evaluation(batch);
    ceres::Problem::EvaluateOptions eval;
    eval.parameter_blocks = blocks_;
    eval.residual_blocks = batch;
    eval.apply_loss_function = true;
    eval.num_threads = 1;
    double cost = 0;
    std::vector<double> gradient;
    const bool ok = problem_->Evaluate(eval, &cost, nullptr, &gradient, nullptr);
    // The batch estimates the full sum: scale it up.
    const double batch_scale = static_cast<double>(residuals_.size()) / batch.size();
    AdamIteration info;
    info.iteration = t;
    info.cost = cost * batch_scale;
    info.reverted = reverted;
    bool finite = ok && std::isfinite(cost) && static_cast<int>(gradient.size()) == num_scalars_;
    double norm2 = 0;
    for (double g : gradient) {
      finite = finite && std::isfinite(g);
      norm2 += g * g;
    }
    info.gradient_norm = std::sqrt(norm2) * batch_scale;
    info.skipped = !finite;
    if (finite) {
      const double lr =
          options_.learning_rate * std::pow(options_.decay, t) * state->divergence.damping;
      // Bias correction counts the steps since the moments were (re)started.
      const int age = t - state->moments_since;
      const double b1t = 1 - std::pow(options_.beta1, age + 1);
      const double b2t = 1 - std::pow(options_.beta2, age + 1);
      int i = 0;
      for (size_t b = 0; b < blocks_.size(); ++b) {
        for (int k = 0; k < sizes_[b]; ++k, ++i) {
          const double g = gradient[i] * batch_scale;
          state->m[i] = options_.beta1 * state->m[i] + (1 - options_.beta1) * g;
          state->v[i] = options_.beta2 * state->v[i] + (1 - options_.beta2) * g * g;
          const double m_hat = state->m[i] / b1t;
          const double v_hat = state->v[i] / b2t;
          const double scale = options_.scale.empty() ? 1.0 : options_.scale[i];
          blocks_[b][k] -= lr * scale * m_hat / (std::sqrt(v_hat) + options_.epsilon);
        }
      }
    }
    if (t >= FirstAveragedStep()) {
      if (state->average.empty()) state->average.assign(num_scalars_, 0.0);
      CHECK_EQ(static_cast<int>(state->average.size()), num_scalars_);
      ++state->averaged;
      int i = 0;
      for (size_t b = 0; b < blocks_.size(); ++b) {
        for (int k = 0; k < sizes_[b]; ++k, ++i) {
          state->average[i] += (blocks_[b][k] - state->average[i]) / state->averaged;
        }
      }
    }
    state->iteration = t + 1;
    if (summary.iterations++ == 0) summary.first_cost = info.cost;
    summary.last_cost = info.cost;
    summary.skipped += info.skipped;
    if (after_step && !after_step(info, *state)) return finish(MinimizerTermination::kStoppedByCaller);
  }
  ApplyAverage(*state);
  return finish(MinimizerTermination::kCompleted);
}

void AdamMinimizer::ApplyAverage(const AdamState& state) {
  if (state.averaged <= 0) return;
  CHECK_EQ(static_cast<int>(state.average.size()), num_scalars_);
  int i = 0;
  for (size_t b = 0; b < blocks_.size(); ++b) {
    for (int k = 0; k < sizes_[b]; ++k, ++i) blocks_[b][k] = state.average[i];
  }
}

}  // namespace ivory
