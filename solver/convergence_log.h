// DIR/convergence.csv of a solve: one row per iteration (iteration, wall seconds, stage,
// training loss, held-out loss or empty, then every physical parameter in layout order). The
// solver rewrites it at every checkpoint and reads it back on --resume, so a malformed file is
// user input: the parser names the file, the line and the cell, and never throws.
#ifndef IVORY_SOLVER_CONVERGENCE_LOG_H_
#define IVORY_SOLVER_CONVERGENCE_LOG_H_

#include <string>
#include <vector>

namespace ivory {

struct ConvergenceRow {
  int iteration = 0;
  double seconds = 0;
  int stage = 0;
  double train_loss = 0;
  double holdout_loss = 0;  // NaN when not evaluated
  std::vector<double> physical;
};

// The file's text: a header naming `parameter_names`, then the rows (17 significant digits).
std::string FormatConvergenceCsv(const std::vector<std::string>& parameter_names,
                                 const std::vector<ConvergenceRow>& rows);

// Parses `text` (read from `path`, which error messages name). Rows from `before_iteration` on
// are dropped (they were logged after the checkpoint being resumed and will be redone). Every
// row must have the header's number of cells, and `parameters` physical values when
// parameters >= 0. Blank lines are skipped. False with *error on anything else.
bool ParseConvergenceCsv(const std::string& text, const std::string& path, int before_iteration,
                         int parameters, std::vector<ConvergenceRow>* rows, std::string* error);

}  // namespace ivory

#endif  // IVORY_SOLVER_CONVERGENCE_LOG_H_
