#include "solver/fit_schedule.h"

#include <string>

namespace ivory {

std::vector<FitStage> PaperSchedule(const FitGroups& groups, int iterations) {
  FitGroups none;
  none.enamel = none.dentin = none.shape = false;
  FitGroups enamel = none;
  enamel.enamel = groups.enamel;
  FitGroups dentin = enamel;
  dentin.dentin = groups.dentin;
  dentin.shape = groups.shape;
  std::vector<FitStage> stages;
  for (const FitGroups& g : {enamel, dentin, groups}) {
    const std::string previous = stages.empty() ? none.ToString() : stages.back().groups.ToString();
    if (g.ToString() != previous) stages.push_back({g, 0});
  }
  const int n = static_cast<int>(stages.size());
  for (int i = 0; i < n; ++i) stages[i].iterations = iterations / n + (i < iterations % n);
  return stages;
}

}  // namespace ivory
