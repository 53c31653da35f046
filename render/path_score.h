// Sparse RGB scores carried along a path (ARCHITECTURE.md §5): S(θ) = Σ ∂ln ψ/∂θ over the
// interactions ψ of the path. Channel c of a score multiplies channel c of a contribution.
// A path touches few parameters, so a score is a short list, and every operation costs
// O(entries), never O(P).
#ifndef IVORY_RENDER_PATH_SCORE_H_
#define IVORY_RENDER_PATH_SCORE_H_

#include <algorithm>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "model/rgb.h"

namespace ivory {

struct ScoreEntry {
  int offset;   // first scalar in the parameter layout
  bool scalar;  // true: one scalar (dentin weight) fed by every channel; false: an RGB triple
  Rgb value;
};

class PathScore {
 public:
  void Clear() { entries_.clear(); }
  // Adds v to the entry of `offset` (merging repeated touches of one parameter).
  void Add(int offset, bool scalar, const Rgb& v) {
    for (ScoreEntry& e : entries_) {
      if (e.offset == offset) {
        e.value += v;
        return;
      }
    }
    entries_.push_back({offset, scalar, v});
  }
  void AddRgb(int offset, const Rgb& v) { Add(offset, false, v); }
  void AddScalar(int offset, const Rgb& v) { Add(offset, true, v); }
  const std::vector<ScoreEntry>& entries() const { return entries_; }

 private:
  std::vector<ScoreEntry> entries_;
};

// A dense per-thread buffer with the list of touched indices: adds cost O(1), and a flush
// returns the touched (index, value) pairs in index order and clears only those.
class GradientAccumulator {
 public:
  explicit GradientAccumulator(int size = 0) : values_(size, 0.0), touched_flag_(size, 0) {}
  void Add(int index, double v) {
    if (!touched_flag_[index]) {
      touched_flag_[index] = 1;
      touched_.push_back(index);
    }
    values_[index] += v;
  }
  void Flush(std::vector<std::pair<int, double>>* out) {
    std::sort(touched_.begin(), touched_.end());
    out->clear();
    out->reserve(touched_.size());
    for (int i : touched_) {
      out->push_back({i, values_[i]});
      values_[i] = 0.0;
      touched_flag_[i] = 0;
    }
    touched_.clear();
  }

 private:
  std::vector<double> values_;
  std::vector<char> touched_flag_;
  std::vector<int> touched_;
};

// Where the gradient pass puts a vertex's contribution L_k (S_k + s_k^NEE).
struct GradientSink {
  // Adjoint mode: Σ_c adjoint_c L_c S_c into `accumulator`.
  Rgb adjoint = Rgb::Zero();
  GradientAccumulator* accumulator = nullptr;
  // Jacobian mode (when rows != nullptr): L_c S_c into row c of the current pixel's 3 x P block.
  Eigen::Matrix<double, 3, Eigen::Dynamic>* rows = nullptr;
  // Estimate the dentin interface term at every crossing of D (GradientPassOptions).
  bool dentin_interface_term = true;
  double interface_continuation_probability = 1;
  bool interface_common_random_numbers = true;

  void Deposit(const Rgb& contribution, const PathScore& score) {
    for (const ScoreEntry& e : score.entries()) {
      // A zero contribution stays zero even where a score is infinite (albedo 0).
      const Rgb v = (contribution == 0).select(Rgb::Zero(), contribution * e.value);
      if (rows) {
        for (int c = 0; c < 3; ++c) (*rows)(c, e.scalar ? e.offset : e.offset + c) += v[c];
      } else if (e.scalar) {
        accumulator->Add(e.offset, (adjoint * v).sum());
      } else {
        for (int c = 0; c < 3; ++c) accumulator->Add(e.offset + c, adjoint[c] * v[c]);
      }
    }
  }
};

}  // namespace ivory

#endif  // IVORY_RENDER_PATH_SCORE_H_
