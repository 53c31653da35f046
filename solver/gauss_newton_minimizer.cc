#include "solver/gauss_newton_minimizer.h"

#include <glog/logging.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "solver/adam_minimizer.h"

namespace ivory {

GaussNewtonMinimizer::GaussNewtonMinimizer(ceres::Problem* problem, std::vector<double*> blocks,
                                           std::vector<ceres::ResidualBlockId> residuals,
                                           std::vector<bool> active,
                                           const GaussNewtonOptions& options)
    : problem_(problem),
      blocks_(std::move(blocks)),
      residuals_(std::move(residuals)),
      active_(std::move(active)),
      options_(options) {
  for (double* b : blocks_) {
    sizes_.push_back(problem_->ParameterBlockSize(b));
    num_scalars_ += sizes_.back();
  }
  CHECK_EQ(static_cast<int>(active_.size()), num_scalars_) << "one active flag per free scalar";
  num_active_ = static_cast<int>(std::count(active_.begin(), active_.end(), true));
  CHECK(options_.step_fraction > 0 && options_.max_step > 0 && options_.min_relative_eigenvalue > 0)
      << "invalid GaussNewtonOptions";
}

std::vector<double*> GaussNewtonMinimizer::ActiveScalars() const {
  std::vector<double*> out;
  int i = 0;
  for (size_t b = 0; b < blocks_.size(); ++b) {
    for (int k = 0; k < sizes_[b]; ++k, ++i) {
      if (active_[i]) out.push_back(blocks_[b] + k);
    }
  }
  return out;
}

int GaussNewtonMinimizer::FirstAveragedStep() const {
  return FirstAveragedIteration(options_.average_tail, options_.max_iterations);
}

Eigen::MatrixXd GaussNewtonMinimizer::HessianInU(const GaussNewtonState& state) const {
  const int n = num_active_;
  CHECK_EQ(state.information.size(), size_t(n) * n);
  const Eigen::MatrixXd a = Eigen::Map<const Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(
      state.information.data(), n, n);
  if (!chain) return a;
  const Eigen::VectorXd d = chain();
  CHECK_EQ(d.size(), n) << "chain: one dx/du per active scalar";
  return d.asDiagonal() * a * d.asDiagonal();
}

bool GaussNewtonMinimizer::RegularisedInverse(const Eigen::MatrixXd& h,
                                              double min_relative_eigenvalue,
                                              Eigen::MatrixXd* inverse) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (h + h.transpose()));
  if (eig.info() != Eigen::Success) return false;
  const double largest = eig.eigenvalues().maxCoeff();
  if (!(largest > 0) || !std::isfinite(largest)) return false;
  const double floor = min_relative_eigenvalue * largest;
  const Eigen::VectorXd d = eig.eigenvalues().cwiseMax(floor).cwiseInverse();
  *inverse = eig.eigenvectors() * d.asDiagonal() * eig.eigenvectors().transpose();
  return true;
}

bool GaussNewtonMinimizer::NoiseShrunkNewtonStep(const Eigen::MatrixXd& h, const Eigen::VectorXd& g,
                                                 const Eigen::MatrixXd& gradient_covariance,
                                                 double min_relative_eigenvalue,
                                                 Eigen::VectorXd* step, int* zeroed) {
  CHECK(g.size() == h.rows() && gradient_covariance.rows() == h.rows() &&
        gradient_covariance.cols() == h.rows())
      << "NoiseShrunkNewtonStep: h, g and the covariance must agree in size";
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (h + h.transpose()));
  if (eig.info() != Eigen::Success) return false;
  const double largest = eig.eigenvalues().maxCoeff();
  if (!(largest > 0) || !std::isfinite(largest)) return false;
  const double floor = min_relative_eigenvalue * largest;
  const Eigen::MatrixXd& v = eig.eigenvectors();
  const Eigen::VectorXd p = v.transpose() * g;                                     // projections
  const Eigen::VectorXd s = (v.transpose() * gradient_covariance * v).diagonal();  // their noise
  Eigen::VectorXd shrunk(p.size());
  *zeroed = 0;
  for (Eigen::Index k = 0; k < p.size(); ++k) {
    const double p2 = p[k] * p[k];
    const double keep = p2 > 0 ? std::max(0.0, 1.0 - std::max(s[k], 0.0) / p2) : 0.0;
    *zeroed += keep == 0;
    shrunk[k] = keep * p[k] / std::max(eig.eigenvalues()[k], floor);
  }
  *step = -(v * shrunk);
  return true;
}

MinimizerSummary GaussNewtonMinimizer::Minimize(GaussNewtonState* state) {
  MinimizerSummary summary;
  auto finish = [&](MinimizerTermination why) {
    return FinishSummary("Gauss-Newton", why, summary);
  };
  const std::vector<double*> scalars = ActiveScalars();
  const int n = num_active_;
  if (n == 0) return finish(MinimizerTermination::kNothingToFit);
  if (state->averaged > 0 && state->iteration - state->averaged < FirstAveragedStep()) {
    state->averaged = 0;
    state->average.clear();
  }
  auto current = [&] {
    std::vector<double> u(n);
    for (int a = 0; a < n; ++a) u[a] = *scalars[a];
    return u;
  };
  std::vector<int> moving;  // the scalars A has a nonzero row for; the others are held
  auto estimate = [&] {
    CHECK(compute_information) << "GaussNewtonMinimizer needs compute_information";
    const Eigen::MatrixXd a = compute_information();
    CHECK(a.rows() == n && a.cols() == n) << "compute_information: expected " << n << " x " << n;
    state->information.resize(size_t(n) * n);
    Eigen::Map<Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(state->information.data(), n, n) = a;
    state->information_at = current();
    state->estimated_iteration = state->iteration;
    ++state->estimates;
  };
  auto find_moving = [&] {
    moving.clear();
    for (int a = 0; a < n; ++a) {
      for (int b = 0; b < n; ++b) {
        if (state->information[size_t(a) * n + b] != 0) {
          moving.push_back(a);
          break;
        }
      }
    }
  };
  if (state->information.empty()) estimate();
  CHECK_EQ(state->information.size(), size_t(n) * n)
      << "stored A does not match the active scalars";
  if (state->information_at.size() != size_t(n)) state->information_at = current();
  find_moving();
  const Eigen::VectorXd clip_all = Eigen::VectorXd::Constant(n, options_.max_step);

  while (state->iteration < options_.max_iterations) {
    const int t = state->iteration;
    GaussNewtonIteration info;
    info.iteration = t;
    if (before_evaluation) before_evaluation(t);
    // ---- Divergence: back to the best monitored iterate, with damped steps from there.
    const MonitoredLoss monitored = monitored_loss ? monitored_loss() : MonitoredLoss{NAN, 0};
    if (ObserveMonitoredLoss(options_.divergence, monitored.loss, monitored.standard_error,
                             current(), &state->divergence)) {
      CHECK_EQ(state->divergence.best.size(), size_t(n));
      for (int a = 0; a < n; ++a) *scalars[a] = state->divergence.best[a];
      info.reverted = true;
      state->averaged = 0;  // the tail average restarts from the best iterate
      state->average.clear();
      LOG(WARNING) << "Gauss-Newton iteration " << t << ": the monitored loss rose "
                   << options_.divergence.patience << " evaluations running; back to the best"
                   << " iterate (loss " << state->divergence.best_loss << "), steps damped to "
                   << state->divergence.damping;
    }
    // ---- A stale matrix: estimated again once the point has moved far from where it was.
    if (options_.reestimate_distance > 0 &&
        t - state->estimated_iteration >= options_.reestimate_min_iterations) {
      double moved = 0;
      for (int a = 0; a < n; ++a) {
        moved = std::max(moved, std::abs(*scalars[a] - state->information_at[a]));
      }
      if (moved > options_.reestimate_distance) {
        estimate();
        find_moving();
        info.reestimated = true;
        LOG(INFO) << "Gauss-Newton iteration " << t << ": moved " << moved
                  << " in u since the matrix was estimated; estimated again";
      }
    }
    ceres::Problem::EvaluateOptions eval;
    eval.parameter_blocks = blocks_;
    eval.residual_blocks = residuals_;
    eval.num_threads = 1;
    double cost = 0;
    std::vector<double> gradient;
    const bool ok = problem_->Evaluate(eval, &cost, nullptr, &gradient, nullptr);
    info.cost = cost;
    bool finite = ok && std::isfinite(cost) && static_cast<int>(gradient.size()) == num_scalars_;
    Eigen::VectorXd g(n);
    for (int i = 0, a = 0; finite && i < num_scalars_; ++i) {
      finite = std::isfinite(gradient[i]);
      if (active_[i]) g[a++] = gradient[i];
    }
    info.skipped = !finite;
    if (finite) {
      info.gradient_norm = g.norm();
      Eigen::VectorXd full = Eigen::VectorXd::Zero(n);
      if (!moving.empty()) {
        const Eigen::MatrixXd h = HessianInU(*state);
        // −H⁻¹ g over the moving scalars, its noisy eigendirections shrunk when asked.
        Eigen::VectorXd newton;
        bool scaled = false;
        if (options_.shrink_noisy_directions && gradient_covariance) {
          const Eigen::MatrixXd noise = gradient_covariance();
          CHECK(noise.rows() == n && noise.cols() == n)
              << "gradient_covariance: expected " << n << " x " << n;
          scaled = NoiseShrunkNewtonStep(h(moving, moving), g(moving), noise(moving, moving),
                                         options_.min_relative_eigenvalue, &newton,
                                         &info.shrunk_directions);
        } else {
          Eigen::MatrixXd h_inverse;
          scaled =
              RegularisedInverse(h(moving, moving), options_.min_relative_eigenvalue, &h_inverse);
          if (scaled) newton = -(h_inverse * g(moving));
        }
        if (scaled) {
          full(moving) = options_.step_fraction * newton;
        } else {
          // No scale from the matrix: a steepest-descent step whose largest component is
          // step_fraction x max_step.
          const double largest = g(moving).cwiseAbs().maxCoeff();
          if (largest > 0) {
            full(moving) = -options_.step_fraction * options_.max_step / largest * g(moving);
          }
          info.gradient_fallback = true;
          LOG_FIRST_N(WARNING, 3)
              << "Gauss-Newton iteration " << t
              << ": the matrix estimate has no positive eigenvalue; steepest-descent step";
        }
      }
      // Component by component: a variable that starts on a transform's flat tail (a clear
      // surface layer at u = 5) asks for a huge step in u; scaling the whole step down to it
      // would stall every other variable.
      Eigen::VectorXd limit = clip_all;
      if (max_step_per_scalar) {
        const Eigen::VectorXd physical = max_step_per_scalar();
        CHECK_EQ(physical.size(), n) << "max_step_per_scalar: one limit per active scalar";
        limit = limit.cwiseMin(physical);
      }
      for (int a = 0; a < n; ++a) {
        if (std::abs(full[a]) > limit[a]) {
          full[a] = std::copysign(limit[a], full[a]);
          info.clamped = true;
        }
      }
      // ---- Candidates: the trust's fraction of the step, kept admissible, tested by CRN.
      Eigen::VectorXd step = Eigen::VectorXd::Zero(n);
      for (int trial = 0;; ++trial) {
        step = state->trust * state->divergence.damping * full;
        for (int a = 0; a < n; ++a) *scalars[a] += step[a];
        if (admissible) {
          CHECK(constrained.empty() || static_cast<int>(constrained.size()) == n)
              << "constrained: one flag per active scalar";
          constexpr int kMaxHalvings = 12;
          int halvings = 0;
          while (!admissible()) {
            const bool give_up = halvings == kMaxHalvings;
            for (int a = 0; a < n; ++a) {
              if (!constrained.empty() && !constrained[a]) continue;
              const double back = give_up ? step[a] : 0.5 * step[a];
              *scalars[a] -= back;
              step[a] -= back;
            }
            if (give_up) break;  // the constrained scalars are back where the step began
            ++halvings;
          }
          info.admissibility_halvings = std::max(info.admissibility_halvings, halvings);
        }
        if (!candidate_loss_change || step.cwiseAbs().maxCoeff() == 0) break;
        double change = 0, se = 0;
        const bool evaluated = candidate_loss_change(&change, &se);
        info.loss_change = change;
        info.loss_change_se = se;
        const bool accept = evaluated && std::isfinite(change) &&
                            change <= std::max(options_.acceptance_sds * std::max(se, 0.0),
                                               options_.acceptance_relative * std::abs(cost));
        if (accept) {
          if (trial == 0) state->trust = std::min(1.0, 2 * state->trust);
          break;
        }
        for (int a = 0; a < n; ++a) *scalars[a] -= step[a];
        step.setZero();
        ++info.rejections;
        ++state->rejected;
        state->trust = std::max(options_.min_trust, 0.5 * state->trust);
        if (trial == options_.max_rejections) {
          info.no_step = true;
          break;
        }
      }
      info.step_norm = step.cwiseAbs().maxCoeff();
    }
    if (t >= FirstAveragedStep()) {
      if (state->average.empty()) state->average.assign(n, 0.0);
      CHECK_EQ(static_cast<int>(state->average.size()), n);
      ++state->averaged;
      for (int a = 0; a < n; ++a) {
        state->average[a] += (*scalars[a] - state->average[a]) / state->averaged;
      }
    }
    state->iteration = t + 1;
    if (summary.iterations++ == 0) summary.first_cost = info.cost;
    summary.last_cost = info.cost;
    summary.skipped += info.skipped;
    if (after_step && !after_step(info, *state))
      return finish(MinimizerTermination::kStoppedByCaller);
  }
  ApplyAverage(*state);
  return finish(MinimizerTermination::kCompleted);
}

void GaussNewtonMinimizer::ApplyAverage(const GaussNewtonState& state) {
  if (state.averaged <= 0) return;
  const std::vector<double*> scalars = ActiveScalars();
  CHECK_EQ(state.average.size(), scalars.size());
  for (size_t a = 0; a < scalars.size(); ++a) *scalars[a] = state.average[a];
}

}  // namespace ivory
