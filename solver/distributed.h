// The processes of one solve (`mpirun -np N ivory_solve ...`, README "Distributed solve"): every
// process runs the same program on the same inputs (SPMD) and only the loops over photos are
// shared out. Each process evaluates its share of the items (photo k of a list on process
// k mod N), the per-item results are exchanged whole (MPI_Allgatherv of doubles), and every
// process then combines them in item order exactly as one process does, so the result does
// not depend on N, bit for bit: no floating-point sum is ever reduced across processes.
// Built without MPI (IVORY_MPI off), or started without mpirun, the group is one process and
// every call below is the plain single-process loop.
#ifndef IVORY_SOLVER_DISTRIBUTED_H_
#define IVORY_SOLVER_DISTRIBUTED_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace ivory {

class ProcessGroup {
 public:
  // The group of this program: MPI_COMM_WORLD once MpiSession started MPI, else one process.
  static const ProcessGroup& World();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool root() const { return rank_ == 0; }
  // Processes of the group on this machine (this one included): they share its cores.
  int local_size() const { return local_size_; }

  // The process that evaluates item k of a list (round robin: lists of equal-cost photos).
  int OwnerOf(int k) const { return k % size_; }

  // Collective. `compute(k)` is called for every k < count that this process owns, in
  // increasing order; returns every item's values, on every process.
  std::vector<std::vector<double>> GatherItems(
      int count, const std::function<std::vector<double>(int k)>& compute) const;

  // Collective: the largest of every process's `value`.
  int MaxOverProcesses(int value) const;
  // Collective: the root's `value` on every process (e.g. whether its write succeeded).
  bool RootsValue(bool value) const;
  // Collective: whether `ok` holds on every process. Every process reads the inputs, so one can
  // fail where the others do not (a file missing on one machine). Then each failing process
  // but the root prints its `*error` to stderr with its rank and host (no other process could
  // report it), and the root's `*error` names how many failed; false on every process.
  bool AllSucceeded(bool ok, std::string* error) const;

  // Doubles this process has received from others in GatherItems calls so far.
  uint64_t doubles_received() const { return doubles_received_; }

 private:
  friend class MpiSession;
  int rank_ = 0, size_ = 1, local_size_ = 1;
  mutable uint64_t doubles_received_ = 0;
};

// Starts MPI for the program's lifetime (main's first statement) when ivory is built with MPI;
// ProcessGroup::World() describes the processes from then on. Without MPI: nothing.
class MpiSession {
 public:
  MpiSession(int* argc, char*** argv);
  ~MpiSession();  // MPI_Finalize
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

 private:
  [[maybe_unused]] bool started_ = false;  // unused without MPI
};

// Whether this build can run distributed (IVORY_MPI).
bool BuiltWithMpi();

}  // namespace ivory

#endif  // IVORY_SOLVER_DISTRIBUTED_H_
