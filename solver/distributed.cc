#include "solver/distributed.h"

#include <glog/logging.h>

#ifdef IVORY_HAVE_MPI
#include <mpi.h>
#endif

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <limits>

namespace ivory {
namespace {

ProcessGroup& MutableWorld() {
  static ProcessGroup world;
  return world;
}

}  // namespace

const ProcessGroup& ProcessGroup::World() { return MutableWorld(); }

bool BuiltWithMpi() {
#ifdef IVORY_HAVE_MPI
  return true;
#else
  return false;
#endif
}

std::vector<std::vector<double>> ProcessGroup::GatherItems(
    int count, const std::function<std::vector<double>(int k)>& compute) const {
  std::vector<std::vector<double>> items(count);
  if (size_ == 1) {
    for (int k = 0; k < count; ++k) items[k] = compute(k);
    return items;
  }
#ifdef IVORY_HAVE_MPI
  // This process's items in increasing order, each as its length then its values.
  std::vector<double> local;
  for (int k = rank_; k < count; k += size_) {
    std::vector<double> v = compute(k);
    local.push_back(static_cast<double>(v.size()));
    local.insert(local.end(), v.begin(), v.end());
  }
  CHECK_LE(local.size(), size_t(std::numeric_limits<int>::max())) << "GatherItems: too large";
  int local_count = static_cast<int>(local.size());
  std::vector<int> counts(size_), displacements(size_, 0);
  MPI_Allgather(&local_count, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  int64_t total = 0;
  for (int r = 0; r < size_; ++r) {
    CHECK_LE(total, int64_t(std::numeric_limits<int>::max())) << "GatherItems: too large";
    displacements[r] = static_cast<int>(total);
    total += counts[r];
  }
  std::vector<double> all(total);
  MPI_Allgatherv(local.data(), local_count, MPI_DOUBLE, all.data(), counts.data(),
                 displacements.data(), MPI_DOUBLE, MPI_COMM_WORLD);
  doubles_received_ += total - local_count;
  for (int r = 0; r < size_; ++r) {
    size_t at = displacements[r];
    for (int k = r; k < count; k += size_) {
      const size_t length = static_cast<size_t>(all[at++]);
      items[k].assign(all.begin() + at, all.begin() + at + length);
      at += length;
    }
    CHECK_EQ(at, size_t(displacements[r]) + counts[r]) << "GatherItems: rank " << r;
  }
#endif
  return items;
}

int ProcessGroup::MaxOverProcesses(int value) const {
#ifdef IVORY_HAVE_MPI
  if (size_ > 1) {
    int out = value;
    MPI_Allreduce(&value, &out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    return out;
  }
#endif
  return value;
}

bool ProcessGroup::RootsValue(bool value) const {
#ifdef IVORY_HAVE_MPI
  if (size_ > 1) {
    int v = value ? 1 : 0;
    MPI_Bcast(&v, 1, MPI_INT, 0, MPI_COMM_WORLD);
    return v != 0;
  }
#endif
  return value;
}

bool ProcessGroup::AllSucceeded(bool ok, std::string* error) const {
  if (size_ == 1) return ok;
  int failed = ok ? 0 : 1;
#ifdef IVORY_HAVE_MPI
  const int mine = failed;
  MPI_Allreduce(&mine, &failed, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
#endif
  if (failed == 0) return true;
  if (failed == size_) return false;  // the same failure everywhere: the root reports its own
  if (!ok && !root()) {
    char host[256] = "?";
    gethostname(host, sizeof(host) - 1);
    std::fprintf(stderr, "process %d of %d (on %s): %s\n", rank_, size_, host, error->c_str());
    std::fflush(stderr);
  }
  const std::string others = std::to_string(ok ? failed : failed - 1) + " of the other " +
                             std::to_string(size_ - 1) + " process(es)";
  if (root()) {
    *error = ok ? others +
                      " failed where process 0 did not (each says why on stderr): every "
                      "process reads the scene, its photos and --out, so a file missing or "
                      "different on one machine does this"
                : *error + " (and " + others + ")";
  } else if (ok) {
    *error = "another process failed";
  }
  return false;
}

MpiSession::MpiSession(int* argc, char*** argv) {
#ifdef IVORY_HAVE_MPI
  // Only under a launcher (mpirun sets these): a plain start stays a plain process, without
  // MPI's start-up cost (a singleton MPI_Init forks a daemon).
  if (!std::getenv("OMPI_COMM_WORLD_SIZE") && !std::getenv("PMIX_RANK") &&
      !std::getenv("PMI_SIZE")) {
    return;
  }
  MPI_Init(argc, argv);
  started_ = true;
  ProcessGroup& world = MutableWorld();
  MPI_Comm_rank(MPI_COMM_WORLD, &world.rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &world.size_);
  MPI_Comm local;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, world.rank_, MPI_INFO_NULL, &local);
  MPI_Comm_size(local, &world.local_size_);
  MPI_Comm_free(&local);
#endif
}

MpiSession::~MpiSession() {
#ifdef IVORY_HAVE_MPI
  if (started_) MPI_Finalize();
#endif
}

}  // namespace ivory
