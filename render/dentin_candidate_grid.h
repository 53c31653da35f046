// Per-cell lists of the dentin triangles that can be nearest to a point of the cell: the
// closest-point query of the sigmoid blend (EmbreeScene::ClosestDentinPoint) then reads a sorted
// list instead of traversing a BVH whose axis-aligned leaf boxes stand off the curved dentin
// (bench/README.md, issue 16: the ball's images −20 %, the incisor's −11 %).
//
// A cell of centre c and half-diagonal h holds every triangle T with |c − T| ≤ d(c) + 2h (capped
// at R + h for the query radius R: EmbreeScene::CellCandidates), where
// d(c) is c's distance to the dentin: for p in the cell, the nearest triangle T* of p has
// |c − T*| ≤ |p − T*| + h = d(p) + h ≤ d(c) + 2h. So the minimum over the list is the minimum
// over the whole dentin, exactly, and the result does not depend on which thread filled a cell
// or when. Cells are filled lazily, by the first query that lands in them.
#ifndef IVORY_RENDER_DENTIN_CANDIDATE_GRID_H_
#define IVORY_RENDER_DENTIN_CANDIDATE_GRID_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

namespace ivory {

class DentinCandidateGrid {
 public:
  // Of a listed triangle T, seen from the cell's centre c: its distance |c − T| (rounded down,
  // still a lower bound) and the unit direction n from c to its closest point x. T is convex
  // and x its point nearest c, so T lies in the half-space (y − x)·n ≥ 0, and for any p
  // |p − T| ≥ |c − T| − (p − c)·n, which for most listed triangles is beyond a query's nearest
  // so far where the triangle inequality |p − T| ≥ |c − T| − |p − c| is not.
  struct Candidate {
    float distance = 0;
    float direction[3] = {0, 0, 0};  // zero where c is on T (no half-space)
  };
  // Triangle indices, nearest to the cell's centre c first, with what bounds their distance
  // from the cell's points: a query at p stops at the first whose |c − T| − max u·n over the
  // directions' cone (at most |p − c|) is beyond its nearest so far. Empty: no triangle within
  // the query radius of any point of the cell.
  struct Candidates {
    std::vector<int> triangles;
    std::vector<Candidate> bounds;
    // A cone about `axis` of half-angle acos(cos_angle) holds every direction: then
    // (p − c)·n ≤ |p − c| cos(max(0, ∠(p − c, axis) − angle)) for all of them, and the stop along
    // the list may subtract that instead of |p − c|. cos_angle −1: no cone (every direction).
    Eigen::Vector3d axis = Eigen::Vector3d::Zero();
    double cos_angle = -1;
  };

  // Cells of edge `cell` over `box`; lists of at most `max_entries` triangles in all are stored
  // (beyond that Insert stores nothing, and the caller keeps its own list for the one query).
  DentinCandidateGrid(const Eigen::AlignedBox3d& box, double cell, int64_t max_entries);
  ~DentinCandidateGrid();
  DentinCandidateGrid(const DentinCandidateGrid&) = delete;
  DentinCandidateGrid& operator=(const DentinCandidateGrid&) = delete;

  // p's cell, or -1 outside the grid.
  int64_t CellIndex(const Eigen::Vector3d& p) const;
  Eigen::Vector3d CellCentre(int64_t index) const;
  // Bounds |p − centre| for every p that CellIndex puts in the cell (rounding included).
  double half_diagonal() const { return half_diagonal_; }

  // The cell's list, or nullptr when it is not filled yet. Thread-safe.
  const Candidates* Find(int64_t index) const;
  // Stores *list (moving it) as the cell's unless another thread stored one first (that one is
  // returned) or the budget is spent (nullptr; *list is left as it was). Thread-safe.
  const Candidates* Insert(int64_t index, Candidates* list);
  // Forgets every list (the dentin moved). Not thread-safe with respect to queries.
  void Clear();

  // Triangles listed in the stored cells.
  int64_t stored_entries() const { return stored_.load(std::memory_order_relaxed); }

 private:
  static constexpr int kBrick = 8;  // cells per brick edge: bricks are allocated when first used
  struct Brick {
    std::atomic<const Candidates*> cells[kBrick * kBrick * kBrick];
    Brick();
    ~Brick();
  };
  int64_t BrickIndex(int64_t index, int* slot) const;

  Eigen::Vector3d origin_;
  double cell_ = 0;
  double half_diagonal_ = 0;
  int64_t dims_[3] = {0, 0, 0};
  int64_t brick_dims_[3] = {0, 0, 0};
  int64_t max_entries_ = 0;
  std::unique_ptr<std::atomic<Brick*>[]> bricks_;
  std::atomic<int64_t> stored_{0};
};

}  // namespace ivory

#endif  // IVORY_RENDER_DENTIN_CANDIDATE_GRID_H_
