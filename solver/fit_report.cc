#include "solver/fit_report.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>

namespace ivory {
namespace {

bool IsFree(const std::vector<bool>& free, int i) { return free.empty() || free[i]; }

void CheckSizes(const ParameterLayout& layout, const std::vector<double>& values,
                const std::vector<double>* truth, const std::vector<bool>& free) {
  CHECK_EQ(values.size(), static_cast<size_t>(layout.size()));
  if (truth != nullptr) CHECK_EQ(truth->size(), static_cast<size_t>(layout.size()));
  CHECK(free.empty() || free.size() == static_cast<size_t>(layout.size()))
      << "free has " << free.size() << " entries, the layout " << layout.size();
}

// Median of the non-NaN entries; NaN when there are none.
double Median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double Max(const std::vector<double>& v) {
  double m = std::numeric_limits<double>::quiet_NaN();
  for (double x : v) {
    if (!std::isnan(x) && !(x <= m)) m = x;
  }
  return m;
}

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

std::string PadRight(const std::string& s, size_t width) {
  return s.size() >= width ? s : s + std::string(width - s.size(), ' ');
}
std::string PadLeft(const std::string& s, size_t width) {
  return s.size() >= width ? s : std::string(width - s.size(), ' ') + s;
}

// Errors of the free scalars, per group, groups in order of first appearance.
std::vector<std::pair<std::string, std::vector<double>>> ErrorsByGroup(
    const ParameterLayout& layout, const std::vector<double>& values,
    const std::vector<double>& truth, const std::vector<bool>& free) {
  std::vector<std::pair<std::string, std::vector<double>>> groups;
  std::map<std::string, size_t> index;
  for (int i = 0; i < layout.size(); ++i) {
    if (!IsFree(free, i)) continue;
    const std::string group = ParameterGroup(layout.name(i));
    auto it = index.find(group);
    if (it == index.end()) {
      it = index.emplace(group, groups.size()).first;
      groups.push_back({group, {}});
    }
    groups[it->second].second.push_back(ParameterError(layout.kind(i), values[i], truth[i]));
  }
  return groups;
}

constexpr size_t kNumberWidth = 14;

}  // namespace

std::string ParameterGroup(const std::string& layout_name) {
  std::string out;
  out.reserve(layout_name.size());
  for (size_t i = 0; i < layout_name.size(); ++i) {
    if (layout_name[i] == '[') {
      const size_t close = layout_name.find(']', i);
      if (close != std::string::npos) {
        i = close;
        continue;
      }
    }
    out += layout_name[i];
  }
  const std::string teeth = "teeth.";
  if (out.compare(0, teeth.size(), teeth) == 0) out.erase(0, teeth.size());
  return out;
}

double ParameterError(ParameterKind kind, double value, double truth) {
  const double diff = std::abs(value - truth);
  if (kind == ParameterKind::kBlendWeight) return diff;
  if (truth == 0.0) {
    if (diff == 0.0) return 0.0;
    return std::isnan(diff) ? diff : std::numeric_limits<double>::infinity();
  }
  return diff / std::abs(truth);
}

std::string FormatFitReport(const ParameterLayout& layout, const std::vector<double>& initial,
                            const std::vector<double>& final_values,
                            const std::vector<double>* truth, const std::vector<bool>& free) {
  CheckSizes(layout, initial, truth, free);
  CheckSizes(layout, final_values, truth, free);
  int num_free = 0;
  size_t name_width = std::string("parameter").size();
  for (int i = 0; i < layout.size(); ++i) {
    if (!IsFree(free, i)) continue;
    ++num_free;
    name_width = std::max(name_width, layout.name(i).size());
  }
  name_width += 2;

  std::string out = "fit report: " + std::to_string(num_free) + " of " +
                    std::to_string(layout.size()) + " parameters free (physical values)\n";
  if (truth != nullptr) {
    out +=
        "error = |final - true| / |true|, except dentin_weights: |final - true| (absolute: the "
        "true weight can be 0)\n";
  }
  out += "\n" + PadRight("parameter", name_width) + PadLeft("initial", kNumberWidth) +
         PadLeft("final", kNumberWidth);
  if (truth != nullptr) out += PadLeft("true", kNumberWidth) + PadLeft("error", kNumberWidth);
  out += "\n";
  for (int i = 0; i < layout.size(); ++i) {
    if (!IsFree(free, i)) continue;
    out += PadRight(layout.name(i), name_width) + PadLeft(Number(initial[i]), kNumberWidth) +
           PadLeft(Number(final_values[i]), kNumberWidth);
    if (truth != nullptr) {
      out += PadLeft(Number((*truth)[i]), kNumberWidth) +
             PadLeft(Number(ParameterError(layout.kind(i), final_values[i], (*truth)[i])),
                     kNumberWidth);
    }
    out += "\n";
  }
  if (truth == nullptr) return out;

  // The start's median error beside the final one: whether the fit moved towards the truth.
  const auto groups = ErrorsByGroup(layout, final_values, *truth, free);
  const auto initial_groups = ErrorsByGroup(layout, initial, *truth, free);
  size_t group_width = std::string("group").size();
  for (const auto& g : groups) group_width = std::max(group_width, g.first.size());
  group_width += 2;
  out += "\nper group (error as above)\n" + PadRight("group", group_width) + PadLeft("count", 8) +
         PadLeft("initial median", kNumberWidth + 2) + PadLeft("median error", kNumberWidth) +
         PadLeft("max error", kNumberWidth) + "\n";
  for (size_t k = 0; k < groups.size(); ++k) {
    const auto& g = groups[k];
    out += PadRight(g.first, group_width) + PadLeft(std::to_string(g.second.size()), 8) +
           PadLeft(Number(Median(initial_groups[k].second)), kNumberWidth + 2) +
           PadLeft(Number(Median(g.second)), kNumberWidth) +
           PadLeft(Number(Max(g.second)), kNumberWidth) + "\n";
  }
  return out;
}

std::map<std::string, double> MedianRelativeErrorByGroup(const ParameterLayout& layout,
                                                         const std::vector<double>& values,
                                                         const std::vector<double>& truth,
                                                         const std::vector<bool>& free) {
  CheckSizes(layout, values, &truth, free);
  std::map<std::string, double> result;
  for (const auto& g : ErrorsByGroup(layout, values, truth, free)) {
    result[g.first] = Median(g.second);
  }
  return result;
}

}  // namespace ivory
