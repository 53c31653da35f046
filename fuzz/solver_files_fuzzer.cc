// libFuzzer target: the readers of a solve's resumable files, solver_state.json
// (ParseSolverState) and convergence.csv (ParseConvergenceCsv). The first byte picks the reader.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "solver/checkpoint.h"
#include "solver/convergence_log.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  std::string error;
  bool ok = false;
  if (data[0] % 2 == 0) {
    ivory::SolverState state;
    ok = ivory::ParseSolverState(text, "solver_state.json", &state, &error);
  } else {
    std::vector<ivory::ConvergenceRow> rows;
    ok = ivory::ParseConvergenceCsv(text, "convergence.csv", 1 << 30, -1, &rows, &error);
  }
  if (!ok && error.empty()) __builtin_trap();
  return 0;
}
