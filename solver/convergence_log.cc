#include "solver/convergence_log.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

namespace ivory {
namespace {

constexpr int kFixedColumns = 5;  // iteration, seconds, stage, train_loss, holdout_loss

std::vector<std::string> SplitCells(const std::string& line) {
  std::vector<std::string> cells;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    cells.push_back(line.substr(start, comma == std::string::npos ? std::string::npos
                                                                   : comma - start));
    if (comma == std::string::npos) return cells;
    start = comma + 1;
  }
}

bool ParseDouble(const std::string& cell, double* value) {
  if (cell.empty()) return false;
  const char* begin = cell.c_str();
  char* end = nullptr;
  errno = 0;
  *value = std::strtod(begin, &end);
  return end == begin + cell.size() && errno != ERANGE;
}

bool ParseInt(const std::string& cell, int* value) {
  if (cell.empty()) return false;
  const char* begin = cell.c_str();
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(begin, &end, 10);
  if (end != begin + cell.size() || errno == ERANGE || v < 0 ||
      v > std::numeric_limits<int>::max()) {
    return false;
  }
  *value = static_cast<int>(v);
  return true;
}

}  // namespace

std::string FormatConvergenceCsv(const std::vector<std::string>& parameter_names,
                                 const std::vector<ConvergenceRow>& rows) {
  std::ostringstream out;
  out.precision(17);
  out << "iteration,seconds,stage,train_loss,holdout_loss";
  for (const std::string& name : parameter_names) out << "," << name;
  out << "\n";
  for (const ConvergenceRow& r : rows) {
    out << r.iteration << "," << r.seconds << "," << r.stage << "," << r.train_loss << ",";
    if (std::isfinite(r.holdout_loss)) out << r.holdout_loss;
    for (double v : r.physical) out << "," << v;
    out << "\n";
  }
  return out.str();
}

bool ParseConvergenceCsv(const std::string& text, const std::string& path, int before_iteration,
                         int parameters, std::vector<ConvergenceRow>* rows, std::string* error) {
  rows->clear();
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  size_t columns = 0;
  auto fail = [&](const std::string& what) {
    *error = path + ":" + std::to_string(line_number) + ": " + what;
    rows->clear();
    return false;
  };
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> cells = SplitCells(line);
    if (columns == 0) {  // the header
      if (cells.size() < size_t(kFixedColumns) || cells[0] != "iteration") {
        return fail("not a convergence log (the header must start with \"iteration,seconds,"
                    "stage,train_loss,holdout_loss\")");
      }
      columns = cells.size();
      if (parameters >= 0 && columns != size_t(kFixedColumns + parameters)) {
        return fail("the header names " + std::to_string(columns - kFixedColumns) +
                    " parameters, the scene has " + std::to_string(parameters));
      }
      continue;
    }
    if (cells.size() != columns) {
      return fail(std::to_string(cells.size()) + " cells, the header has " +
                  std::to_string(columns));
    }
    ConvergenceRow r;
    auto bad = [&](size_t i) {
      return fail("cell " + std::to_string(i + 1) + " \"" + cells[i] + "\" is not a number");
    };
    if (!ParseInt(cells[0], &r.iteration)) return bad(0);
    if (r.iteration >= before_iteration) break;  // logged after the checkpoint: redone
    if (!ParseDouble(cells[1], &r.seconds)) return bad(1);
    if (!ParseInt(cells[2], &r.stage)) return bad(2);
    if (!ParseDouble(cells[3], &r.train_loss)) return bad(3);
    r.holdout_loss = std::numeric_limits<double>::quiet_NaN();
    if (!cells[4].empty() && !ParseDouble(cells[4], &r.holdout_loss)) return bad(4);
    r.physical.resize(columns - kFixedColumns);
    for (size_t i = kFixedColumns; i < columns; ++i) {
      if (!ParseDouble(cells[i], &r.physical[i - kFixedColumns])) return bad(i);
    }
    if (!rows->empty() && r.iteration <= rows->back().iteration) {
      return fail("iteration " + cells[0] + " does not follow " +
                  std::to_string(rows->back().iteration));
    }
    rows->push_back(std::move(r));
  }
  if (columns == 0 && line_number > 0) return fail("no header");
  return true;
}

}  // namespace ivory
