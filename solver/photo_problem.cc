#include "solver/photo_problem.h"

#include <glog/logging.h>

#include <algorithm>
#include <sstream>

namespace ivory {

bool FitGroups::Parse(const std::string& list, FitGroups* g, std::string* error) {
  FitGroups out;
  out.enamel = out.dentin = out.shape = out.surface = out.gums = out.diffuse = out.phase = false;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item == "enamel") out.enamel = true;
    else if (item == "dentin") out.dentin = true;
    else if (item == "shape") out.shape = true;
    else if (item == "surface") out.surface = true;
    else if (item == "gums") out.gums = true;
    else if (item == "diffuse") out.diffuse = true;
    else if (item == "phase") out.phase = true;
    else if (!item.empty()) {
      *error = "--fit: unknown group '" + item +
               "' (groups: enamel, dentin, shape, surface, gums, diffuse, phase)";
      return false;
    }
  }
  *g = out;
  return true;
}

std::string FitGroups::ToString() const {
  std::string s;
  auto add = [&s](bool on, const char* name) {
    if (!on) return;
    if (!s.empty()) s += ",";
    s += name;
  };
  add(enamel, "enamel");
  add(dentin, "dentin");
  add(shape, "shape");
  add(surface, "surface");
  add(gums, "gums");
  add(diffuse, "diffuse");
  add(phase, "phase");
  return s;
}

bool FitGroups::Fits(const std::string& name) const {
  auto ends_with = [&name](const std::string& suffix) {
    return name.size() >= suffix.size() &&
           name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (name.rfind("gums", 0) == 0) return ends_with(".medium") ? gums : surface && gums;
  if (name.rfind("diffuse", 0) == 0) return diffuse;
  if (ends_with(".enamel")) return enamel;
  if (ends_with(".dentin")) return dentin;
  if (ends_with(".dentin_weights")) return shape;
  if (ends_with(".surface")) return surface;
  return false;
}

PhotoProblem::PhotoProblem(SceneEvaluator* evaluator, const std::vector<int>& training,
                           const std::vector<double>& u)
    : evaluator_(evaluator), training_(training), u_(u) {
  callback_ = std::make_unique<SceneUpdateCallback>(evaluator_, u_.data(), training);
  ceres::Problem::Options options;
  options.evaluation_callback = callback_.get();
  options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  problem_ = std::make_unique<ceres::Problem>(options);
  const auto& blocks = evaluator_->layout().blocks();
  std::vector<double*> pointers;
  for (const ParameterBlock& b : blocks) {
    pointers.push_back(u_.data() + b.offset);
    problem_->AddParameterBlock(pointers.back(), b.size);
  }
  last_batch_losses_.resize(training.size());  // never resized again: the sinks point into it
  for (size_t i = 0; i < training.size(); ++i) {
    residuals_.push_back(problem_->AddResidualBlock(
        new PhotoCostFunction(evaluator_, training[i], &last_batch_losses_[i]), nullptr, pointers));
  }
}

void PhotoProblem::SetNextEvaluation(const std::vector<ceres::ResidualBlockId>& blocks) {
  std::vector<int> photos;
  for (ceres::ResidualBlockId id : blocks) {
    const auto at = std::find(residuals_.begin(), residuals_.end(), id);
    CHECK(at != residuals_.end()) << "not a residual block of this problem";
    photos.push_back(training_[at - residuals_.begin()]);
  }
  callback_->set_next_photos(std::move(photos));
}

std::vector<double*> PhotoProblem::SetFitGroups(const FitGroups& groups, bool phase_manifolds) {
  std::vector<double*> free;
  evaluator_->set_dentin_interface_term(groups.shape);  // only the weights' derivatives need it
  const ParameterLayout& layout = evaluator_->layout();
  const auto& blocks = layout.blocks();
  for (size_t b = 0; b < blocks.size(); ++b) {
    double* p = u_.data() + blocks[b].offset;
    if (!groups.Fits(blocks[b].name)) {
      problem_->SetParameterBlockConstant(p);
      continue;
    }
    problem_->SetParameterBlockVariable(p);
    free.push_back(p);
    if (!phase_manifolds || groups.phase) continue;
    std::vector<int> constant;
    for (int i = 0; i < blocks[b].size; ++i) {
      const ParameterKind kind = layout.kind(blocks[b].offset + i);
      if (kind == ParameterKind::kBeta || kind == ParameterKind::kG) constant.push_back(i);
    }
    if (!constant.empty()) {
      problem_->SetManifold(p, new ceres::SubsetManifold(blocks[b].size, constant));
    }
  }
  return free;
}

std::vector<bool> PhotoProblem::FreeMask(const ParameterLayout& layout, const FitGroups& groups) {
  std::vector<bool> mask(layout.size(), false);
  for (const ParameterBlock& b : layout.blocks()) {
    if (!groups.Fits(b.name)) continue;
    for (int i = 0; i < b.size; ++i) {
      const ParameterKind kind = layout.kind(b.offset + i);
      const bool phase = kind == ParameterKind::kBeta || kind == ParameterKind::kG;
      mask[b.offset + i] = groups.phase || !phase;
    }
  }
  return mask;
}

}  // namespace ivory
