#include "solver/fit_report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace ivory {
namespace {

// One tooth with a constant absorption and one diffuse proxy: 15 + 15 + 3 + 3 + 3 scalars.
ParameterLayout SmallLayout() {
  LayoutDescription d;
  d.teeth.push_back({"11", 0});
  d.diffuse.push_back("cavity");
  return ParameterLayout(d);
}

struct Fixture {
  ParameterLayout layout = SmallLayout();
  std::vector<double> initial, final_values, truth;
  std::vector<bool> free;

  Fixture() {
    const int n = layout.size();
    initial.assign(n, 1.0);
    final_values.assign(n, 7.0);
    truth.assign(n, 0.0);  // non-free scalars: an error of +inf if they were counted
    free.assign(n, false);
    Set(layout.ToothMedium(0, false, MediumParameter::kSigmaT), {2, 4, 8}, {2.2, 3, 8});
    Set(layout.ToothMedium(0, false, MediumParameter::kAlbedo), {0.5, 0.5, 0.5}, {0.55, 0.5, 0.4});
    Set(layout.ToothDentinWeights(0), {0, 1, -0.5}, {0.3, 1.5, -0.5});
    Set(layout.DiffuseAlbedo(0), {0.2, 0.4, 0.8}, {0.3, 0.4, 0.6});
  }
  void Set(int offset, std::vector<double> t, std::vector<double> f) {
    for (int c = 0; c < 3; ++c) {
      truth[offset + c] = t[c];
      final_values[offset + c] = f[c];
      initial[offset + c] = 0.5 * t[c] + 0.25;
      free[offset + c] = true;
    }
  }
};

// The whitespace-separated fields of the report line that starts with `name` + ' '.
std::vector<std::string> Row(const std::string& report, const std::string& name) {
  std::istringstream lines(report);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.compare(0, name.size() + 1, name + " ") == 0) {
      std::istringstream fields(line);
      std::vector<std::string> out;
      std::string f;
      while (fields >> f) out.push_back(f);
      return out;
    }
  }
  return {};
}

TEST(FitReportTest, ParameterGroups) {
  EXPECT_EQ(ParameterGroup("teeth[0].enamel.sigma_t[1]"), "enamel.sigma_t");
  EXPECT_EQ(ParameterGroup("teeth[12].dentin.phase.g1[0]"), "dentin.phase.g1");
  EXPECT_EQ(ParameterGroup("teeth[0].dentin_weights[1]"), "dentin_weights");
  EXPECT_EQ(ParameterGroup("teeth[0].surface.absorption[0]"), "surface.absorption");
  EXPECT_EQ(ParameterGroup("teeth[3].surface.absorption_texture[12][1]"),
            "surface.absorption_texture");
  EXPECT_EQ(ParameterGroup("gums[0].medium.albedo[0]"), "gums.medium.albedo");
  EXPECT_EQ(ParameterGroup("diffuse[2].albedo[2]"), "diffuse.albedo");

  // Every name the layout produces maps to a group without brackets, and two teeth share theirs.
  LayoutDescription d;
  d.teeth = {{"11", 0}, {"12", 2}};
  d.gums = {{"upper", 0}};
  d.diffuse = {"cavity"};
  const ParameterLayout layout(d);
  for (int i = 0; i < layout.size(); ++i) {
    EXPECT_EQ(ParameterGroup(layout.name(i)).find('['), std::string::npos) << layout.name(i);
  }
  EXPECT_EQ(ParameterGroup(layout.name(layout.ToothMedium(0, true, MediumParameter::kG2) + 2)),
            ParameterGroup(layout.name(layout.ToothMedium(1, true, MediumParameter::kG2))));
  EXPECT_EQ(ParameterGroup(layout.name(layout.ToothAbsorption(1) + 4)),
            "surface.absorption_texture");
}

TEST(FitReportTest, Errors) {
  EXPECT_DOUBLE_EQ(ParameterError(ParameterKind::kSigmaT, 3.0, 4.0), 0.25);
  EXPECT_DOUBLE_EQ(ParameterError(ParameterKind::kG, -0.3, -0.4), 0.25);  // |truth|
  EXPECT_DOUBLE_EQ(ParameterError(ParameterKind::kBlendWeight, 0.3, 0.0), 0.3);
  EXPECT_DOUBLE_EQ(ParameterError(ParameterKind::kBlendWeight, -1.0, 0.5), 1.5);
  EXPECT_EQ(ParameterError(ParameterKind::kG, 0.0, 0.0), 0.0);
  EXPECT_EQ(ParameterError(ParameterKind::kG, 0.1, 0.0), std::numeric_limits<double>::infinity());
}

TEST(FitReportTest, MediansPerGroupRespectFreeMask) {
  Fixture f;
  const auto medians = MedianRelativeErrorByGroup(f.layout, f.final_values, f.truth, f.free);
  ASSERT_EQ(medians.size(), 4u);
  EXPECT_NEAR(medians.at("enamel.sigma_t"), 0.1, 1e-12);   // {0.1, 0.25, 0}
  EXPECT_NEAR(medians.at("enamel.albedo"), 0.1, 1e-12);    // {0.1, 0, 0.2}
  EXPECT_NEAR(medians.at("dentin_weights"), 0.3, 1e-12);   // absolute {0.3, 0.5, 0}
  EXPECT_NEAR(medians.at("diffuse.albedo"), 0.25, 1e-12);  // {0.5, 0, 0.25}

  // Two free scalars: the mean of both.
  f.free[f.layout.ToothMedium(0, false, MediumParameter::kSigmaT) + 2] = false;
  const auto two = MedianRelativeErrorByGroup(f.layout, f.final_values, f.truth, f.free);
  EXPECT_NEAR(two.at("enamel.sigma_t"), 0.175, 1e-12);

  // Everything free: the fixed scalars' groups appear (truth 0, final 7: +inf relative error).
  const auto all = MedianRelativeErrorByGroup(f.layout, f.final_values, f.truth, {});
  EXPECT_EQ(all.size(), 13u);  // 10 medium groups, dentin weights, absorption, diffuse albedo
  EXPECT_EQ(all.at("dentin.phase.g2"), std::numeric_limits<double>::infinity());
  EXPECT_NEAR(all.at("dentin_weights"), 0.3, 1e-12);
}

TEST(FitReportTest, TableWithTruth) {
  Fixture f;
  const std::string report = FormatFitReport(f.layout, f.initial, f.final_values, &f.truth, f.free);
  EXPECT_NE(report.find("12 of 39 parameters free"), std::string::npos) << report;
  EXPECT_NE(report.find("absolute"), std::string::npos) << report;

  EXPECT_EQ(Row(report, "teeth[0].enamel.sigma_t[1]"),
            (std::vector<std::string>{"teeth[0].enamel.sigma_t[1]", "2.25", "3", "4", "0.25"}))
      << report;
  EXPECT_EQ(Row(report, "teeth[0].dentin_weights[0]"),
            (std::vector<std::string>{"teeth[0].dentin_weights[0]", "0.25", "0.3", "0", "0.3"}));
  EXPECT_EQ(Row(report, "diffuse[0].albedo[0]"),
            (std::vector<std::string>{"diffuse[0].albedo[0]", "0.35", "0.3", "0.2", "0.5"}));
  // Fixed parameters are not listed.
  EXPECT_EQ(report.find("enamel.phase"), std::string::npos) << report;
  EXPECT_EQ(report.find("dentin.sigma_t"), std::string::npos) << report;

  // Group summary: count, median at the start, median, max. Initial = truth / 2 + 0.25:
  // sigma_t errors {0.375, 0.4375, 0.46875}, weights |.| {0.25, 0.25, 0.5}, diffuse albedo
  // {0.75, 0.125, 0.1875}.
  EXPECT_EQ(Row(report, "enamel.sigma_t"),
            (std::vector<std::string>{"enamel.sigma_t", "3", "0.4375", "0.1", "0.25"}));
  EXPECT_EQ(Row(report, "dentin_weights"),
            (std::vector<std::string>{"dentin_weights", "3", "0.25", "0.3", "0.5"}));
  EXPECT_EQ(Row(report, "diffuse.albedo"),
            (std::vector<std::string>{"diffuse.albedo", "3", "0.1875", "0.25", "0.5"}));

  // Fixed width: every row of the parameter table has the header's length.
  std::istringstream lines(report);
  std::string line;
  size_t header = 0;
  int rows = 0;
  while (std::getline(lines, line)) {
    if (line.compare(0, 9, "parameter") == 0) header = line.size();
    if (line.compare(0, 6, "teeth[") == 0 || line.compare(0, 8, "diffuse[") == 0) {
      EXPECT_EQ(line.size(), header) << line;
      ++rows;
    }
  }
  EXPECT_EQ(rows, 12);
}

TEST(FitReportTest, TableWithoutTruth) {
  Fixture f;
  const std::string report = FormatFitReport(f.layout, f.initial, f.final_values, nullptr, f.free);
  EXPECT_EQ(Row(report, "teeth[0].enamel.albedo[2]"),
            (std::vector<std::string>{"teeth[0].enamel.albedo[2]", "0.5", "0.4"}))
      << report;
  EXPECT_EQ(report.find("true"), std::string::npos) << report;
  EXPECT_EQ(report.find("median"), std::string::npos) << report;
}

}  // namespace
}  // namespace ivory
