#include "render/dentin_candidate_grid.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>

namespace ivory {

DentinCandidateGrid::Brick::Brick() {
  for (auto& c : cells) c.store(nullptr, std::memory_order_relaxed);
}

DentinCandidateGrid::Brick::~Brick() {
  for (auto& c : cells) delete c.load(std::memory_order_relaxed);
}

DentinCandidateGrid::DentinCandidateGrid(const Eigen::AlignedBox3d& box, double cell,
                                         int64_t max_entries)
    : origin_(box.min()), cell_(cell), max_entries_(max_entries) {
  CHECK(cell > 0 && !box.isEmpty()) << "a candidate grid needs a box and a positive cell size";
  int64_t bricks = 1;
  for (int k = 0; k < 3; ++k) {
    dims_[k] = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(box.sizes()[k] / cell)));
    brick_dims_[k] = (dims_[k] + kBrick - 1) / kBrick;
    bricks *= brick_dims_[k];
  }
  CHECK_LE(bricks, int64_t{1} << 24) << "candidate grid too fine for its box";
  bricks_.reset(new std::atomic<Brick*>[bricks]);
  for (int64_t b = 0; b < bricks; ++b) bricks_[b].store(nullptr, std::memory_order_relaxed);
  // The centre's offset from any point of its cell, with room for the rounding of CellIndex and
  // CellCentre (both a few ulps of the coordinates).
  half_diagonal_ = 0.5 * std::sqrt(3.0) * cell * (1 + 1e-9) +
                   1e-12 * (1 + origin_.cwiseAbs().maxCoeff() + box.sizes().maxCoeff());
}

DentinCandidateGrid::~DentinCandidateGrid() { Clear(); }

int64_t DentinCandidateGrid::CellIndex(const Eigen::Vector3d& p) const {
  int64_t i[3];
  for (int k = 0; k < 3; ++k) {
    const double x = (p[k] - origin_[k]) / cell_;
    if (!(x >= 0) || x >= static_cast<double>(dims_[k])) return -1;  // also NaN
    i[k] = static_cast<int64_t>(x);
  }
  return (i[2] * dims_[1] + i[1]) * dims_[0] + i[0];
}

Eigen::Vector3d DentinCandidateGrid::CellCentre(int64_t index) const {
  const int64_t x = index % dims_[0];
  const int64_t y = (index / dims_[0]) % dims_[1];
  const int64_t z = index / (dims_[0] * dims_[1]);
  return origin_ + cell_ * Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5);
}

int64_t DentinCandidateGrid::BrickIndex(int64_t index, int* slot) const {
  const int64_t x = index % dims_[0];
  const int64_t y = (index / dims_[0]) % dims_[1];
  const int64_t z = index / (dims_[0] * dims_[1]);
  *slot = static_cast<int>(((z % kBrick) * kBrick + y % kBrick) * kBrick + x % kBrick);
  return ((z / kBrick) * brick_dims_[1] + y / kBrick) * brick_dims_[0] + x / kBrick;
}

const DentinCandidateGrid::Candidates* DentinCandidateGrid::Find(int64_t index) const {
  int slot;
  const Brick* brick = bricks_[BrickIndex(index, &slot)].load(std::memory_order_acquire);
  return brick ? brick->cells[slot].load(std::memory_order_acquire) : nullptr;
}

const DentinCandidateGrid::Candidates* DentinCandidateGrid::Insert(int64_t index,
                                                                   Candidates* list) {
  const int64_t entries = static_cast<int64_t>(list->triangles.size());
  if (stored_.load(std::memory_order_relaxed) + entries > max_entries_) return nullptr;
  int slot;
  std::atomic<Brick*>& b = bricks_[BrickIndex(index, &slot)];
  Brick* brick = b.load(std::memory_order_acquire);
  if (!brick) {
    auto fresh = std::make_unique<Brick>();
    if (b.compare_exchange_strong(brick, fresh.get(), std::memory_order_acq_rel)) {
      brick = fresh.release();
    }  // else `brick` now holds the other thread's
  }
  auto mine = std::make_unique<Candidates>(std::move(*list));
  const Candidates* expected = nullptr;
  if (brick->cells[slot].compare_exchange_strong(expected, mine.get(), std::memory_order_acq_rel)) {
    stored_.fetch_add(entries, std::memory_order_relaxed);
    return mine.release();
  }
  return expected;  // another thread's list: the same set (both are exact)
}

void DentinCandidateGrid::Clear() {
  const int64_t bricks = brick_dims_[0] * brick_dims_[1] * brick_dims_[2];
  for (int64_t i = 0; i < bricks; ++i) delete bricks_[i].exchange(nullptr);
  stored_.store(0, std::memory_order_relaxed);
}

}  // namespace ivory
