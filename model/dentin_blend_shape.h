// The deformable dentin surface D(c) = B0 + sum_k c_k (Bk - B0), k = 1..3 (buccal, proximal,
// occlusal modes; paper eq. 5, ARCHITECTURE.md §3). Holds B0 and the per-vertex deltas
// dBk = Bk - B0, which are also what the shape derivatives (ARCHITECTURE.md §5) multiply.
#ifndef IVORY_MODEL_DENTIN_BLEND_SHAPE_H_
#define IVORY_MODEL_DENTIN_BLEND_SHAPE_H_

#include <Eigen/Core>
#include <string>
#include <vector>

namespace ivory {

class DentinBlendShape {
 public:
  static constexpr int kMaxModes = 3;

  DentinBlendShape() = default;

  // base: B0 vertex positions; modes: B1..Bm positions, m <= 3, each with base's vertex count
  // and order. Returns false and sets *error (naming the mode and both counts) when base is
  // empty, there are more than 3 modes, or a mode's vertex count differs; *this is then left
  // unchanged.
  bool Init(const std::vector<Eigen::Vector3d>& base,
            const std::vector<std::vector<Eigen::Vector3d>>& modes, std::string* error);

  int num_vertices() const { return static_cast<int>(base_.size()); }
  int num_modes() const { return static_cast<int>(deltas_.size()); }

  const std::vector<Eigen::Vector3d>& base() const { return base_; }
  // Bk - B0 for mode k in [0, num_modes()), vertex i.
  const Eigen::Vector3d& delta(int mode, int vertex) const;

  // positions = B0 + sum_k weights[k] (Bk - B0) over the num_modes() modes (weights of absent
  // modes are ignored). positions is resized to num_vertices().
  void Deform(const Eigen::Vector3d& weights, std::vector<Eigen::Vector3d>* positions) const;

 private:
  std::vector<Eigen::Vector3d> base_;
  std::vector<std::vector<Eigen::Vector3d>> deltas_;
};

}  // namespace ivory

#endif  // IVORY_MODEL_DENTIN_BLEND_SHAPE_H_
