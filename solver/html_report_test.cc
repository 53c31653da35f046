#include "solver/html_report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include "data/file_util.h"
#include "tests/test_util.h"

namespace ivory {
namespace {

int Count(const std::string& text, const std::string& needle) {
  int n = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

// One tooth with a constant absorption and one diffuse proxy; the enamel (15 scalars) and the
// diffuse albedo (3) free.
struct Fixture {
  ParameterLayout layout;
  HtmlReportInputs in;
  int num_free = 0;

  Fixture() {
    LayoutDescription d;
    d.teeth.push_back({"11", 0});
    d.diffuse.push_back("cavity");
    layout = ParameterLayout(d);
    const int n = layout.size();
    in.layout = &layout;
    in.initial.assign(n, 1.0);
    in.final_values.assign(n, 2.0);
    in.free.assign(n, false);
    for (int i = 0; i < n; ++i) {
      const std::string& name = layout.name(i);
      if (name.find(".enamel.") != std::string::npos || name.rfind("diffuse", 0) == 0) {
        in.free[i] = true;
        ++num_free;
      }
    }
    in.command_line = {"ivory_solve", "--scene=a<b>&\"c\".json", "--holdout=light:L 1"};
    in.start_time = "2026-12-16 20:30:05 UTC";
    in.scene_path = "a<b>&\"c\".json";
    in.optimizer = "gauss_newton";
    in.safeguards = "0 candidate step(s) rejected";
    in.iterations = 4;
    in.seconds = 2.0;
    in.train_loss_first = 0.5;
    in.train_loss_last = 0.25;
    in.convergence_png = "convergence.png";
    in.compare_spp = 64;
    ReportPhoto fitted;
    fitted.camera = "left";
    fitted.light = "L00";
    fitted.image = "compare/left_L00.png";
    fitted.loss = 1e-3;
    ReportPhoto held;
    held.camera = "a#b<i>";
    held.light = "L 1";
    held.held_out = true;
    held.image = "compare/a#b<i>_L 1.png";
    in.photos = {fitted, held};
  }
};

TEST(HtmlReportTest, EscapesEveryStringFromTheRun) {
  EXPECT_EQ(HtmlEscape("<a href=\"x\">&'</a>"), "&lt;a href=&quot;x&quot;&gt;&amp;&#39;&lt;/a&gt;");
  Fixture f;
  const std::string html = BuildHtmlReport(f.in);
  // The scene path, the command line and the camera name carry markup; none of it survives.
  EXPECT_EQ(html.find("a<b>"), std::string::npos);
  EXPECT_EQ(html.find("<i>"), std::string::npos);
  EXPECT_EQ(html.find("\"c\""), std::string::npos);
  EXPECT_NE(html.find("<td id=\"scene\">a&lt;b&gt;&amp;&quot;c&quot;.json</td>"), std::string::npos)
      << html;
  // argv is shell-quoted (an argument with a space or markup in single quotes), then escaped.
  EXPECT_NE(html.find("<code id=\"command-line\">ivory_solve &#39;--scene=a&lt;b&gt;&amp;&quot;"
                      "c&quot;.json&#39; &#39;--holdout=light:L 1&#39;</code>"),
            std::string::npos)
      << html;
  EXPECT_NE(html.find("data-camera=\"a#b&lt;i&gt;\""), std::string::npos);
}

TEST(HtmlReportTest, OneRowPerFreeParameterInLayoutOrder) {
  Fixture f;
  const std::string html = BuildHtmlReport(f.in);
  EXPECT_EQ(Count(html, "<tr class=\"param\""), f.num_free);
  const std::regex row("<tr class=\"param\" data-name=\"([^\"]*)\"");
  std::vector<std::string> names;
  for (std::sregex_iterator it(html.begin(), html.end(), row), end; it != end; ++it) {
    names.push_back((*it)[1]);
  }
  std::vector<std::string> expected;
  for (int i = 0; i < f.layout.size(); ++i) {
    if (f.in.free[i]) expected.push_back(f.layout.name(i));
  }
  EXPECT_EQ(names, expected);
  EXPECT_NE(html.find(std::to_string(f.num_free) + " of " + std::to_string(f.layout.size()) +
                      " scalars free"),
            std::string::npos);
  // An empty free mask frees every scalar.
  f.in.free.clear();
  EXPECT_EQ(Count(BuildHtmlReport(f.in), "<tr class=\"param\""), f.layout.size());
}

TEST(HtmlReportTest, TruthColumnsOnlyWithATruth) {
  Fixture f;
  std::string html = BuildHtmlReport(f.in);
  EXPECT_EQ(html.find("<th>true</th>"), std::string::npos);
  EXPECT_EQ(html.find("<th>error</th>"), std::string::npos);
  EXPECT_EQ(html.find("Per group"), std::string::npos);
  // Five cells per row without a truth: name, initial, final, standard error (none: a dash).
  EXPECT_NE(html.find("<td class=\"number\">1</td><td class=\"number\">2</td>"
                      "<td class=\"number se\">\xe2\x80\x94</td></tr>"),
            std::string::npos);

  f.in.truth.assign(f.layout.size(), 4.0);
  html = BuildHtmlReport(f.in);
  EXPECT_NE(html.find("<th>true</th><th>error</th>"), std::string::npos);
  // final 2, true 4: error |2 - 4| / 4 for a sigma_t; |2 - 4| for nothing here (no weights free).
  EXPECT_NE(html.find("<td class=\"number\">4</td><td class=\"number\">0.5</td></tr>"),
            std::string::npos)
      << html;
  // One group row per group of free scalars (enamel: sigma_t, albedo, 3 phase groups; diffuse).
  EXPECT_EQ(Count(html, "<tr class=\"group\""), 6);
  EXPECT_NE(html.find("data-group=\"enamel.sigma_t\"><td>enamel.sigma_t</td><td "
                      "class=\"number\">3</td><td class=\"number\">0.5</td>"),
            std::string::npos)
      << html;
  // No standard errors: no error-in-SEs column.
  EXPECT_EQ(html.find("/ SE</th>"), std::string::npos);
}

TEST(HtmlReportTest, StandardErrorsWhereComputed) {
  Fixture f;
  f.in.truth.assign(f.layout.size(), 4.0);
  f.in.standard_error.assign(f.layout.size(), std::nan(""));
  const int sigma_t = f.layout.ToothMedium(0, false, MediumParameter::kSigmaT);
  f.in.standard_error[sigma_t] = 0.25;
  f.in.standard_error_note = "at the fitted values <test>";
  const std::string html = BuildHtmlReport(f.in);
  EXPECT_EQ(Count(html, "<td class=\"number se\">0.25</td>"), 1);
  EXPECT_EQ(Count(html, "<td class=\"number se\">\xe2\x80\x94</td>"), f.num_free - 1);
  // |2 - 4| / 0.25 = 8 standard errors.
  EXPECT_NE(html.find("<td class=\"number se\">0.25</td><td class=\"number\">4</td><td "
                      "class=\"number\">0.5</td><td class=\"number\">8</td></tr>"),
            std::string::npos)
      << html;
  EXPECT_NE(html.find("Standard errors: at the fitted values &lt;test&gt;"), std::string::npos);
}

TEST(HtmlReportTest, ImagesAreRelativeAndPercentEncoded) {
  EXPECT_EQ(UrlPathEscape("compare/a#b c?%.png"), "compare/a%23b%20c%3F%25.png");
  Fixture f;
  std::string html = BuildHtmlReport(f.in);
  const std::regex src("(src|srcset|href)=\"([^\"]*)\"");
  std::vector<std::string> sources;
  for (std::sregex_iterator it(html.begin(), html.end(), src), end; it != end; ++it) {
    sources.push_back((*it)[2]);
  }
  EXPECT_EQ(sources,
            (std::vector<std::string>{"convergence.png", "convergence.png", "compare/left_L00.png",
                                      "compare/a%23b%3Ci%3E_L%201.png"}));
  EXPECT_EQ(Count(html, "<img "), 3);
  // Each photo marked fitted or held out, the held-out one without a loss (NaN: not evaluated).
  EXPECT_EQ(Count(html, "data-role=\"fitted\""), 1);
  EXPECT_EQ(Count(html, "data-role=\"held-out\""), 1);
  EXPECT_EQ(Count(html, "<span class=\"loss\">"), 1);
  EXPECT_NE(html.find("<span class=\"loss\">1.0000e-03</span>"), std::string::npos);
  EXPECT_NE(html.find("<td id=\"photo-counts\">1 fitted, 1 held out</td>"), std::string::npos);

  // With an SVG: the page shows it, the PNG the fallback.
  f.in.convergence_svg = "convergence.svg";
  html = BuildHtmlReport(f.in);
  EXPECT_NE(html.find("<picture><source srcset=\"convergence.svg\" type=\"image/svg+xml\"><img "
                      "class=\"convergence\" src=\"convergence.png\""),
            std::string::npos)
      << html;
  // Without comparison images: no <img> for the photos, a note instead.
  f.in.photos[0].image.clear();
  f.in.photos[1].image.clear();
  EXPECT_EQ(Count(BuildHtmlReport(f.in), "<img "), 1);
}

TEST(HtmlReportTest, TimingsAndLossesFromTheRows) {
  Fixture f;
  std::vector<ConvergenceRow> rows(3);
  rows[0] = {1, 0.5, 0, 0.8, 0.9, {}};
  rows[1] = {2, 1.0, 0, 0.6, std::nan(""), {}};
  rows[2] = {8, 4.0, 0, 0.4, 0.7, {}};
  SetTimingsFromRows(rows, &f.in);
  EXPECT_EQ(f.in.iterations, 8);
  EXPECT_EQ(f.in.seconds, 4.0);
  EXPECT_EQ(f.in.train_loss_first, 0.8);
  EXPECT_EQ(f.in.holdout_loss_last, 0.7);
  const std::string html = BuildHtmlReport(f.in);
  EXPECT_NE(html.find("<td id=\"seconds\">4 s in all, 0.5 s per iteration (mean)</td>"),
            std::string::npos)
      << html;
  EXPECT_NE(html.find("<td id=\"train-loss\">8.0000e-01 \xe2\x86\x92 4.0000e-01</td>"),
            std::string::npos);
  EXPECT_NE(html.find("<td id=\"holdout-loss\">9.0000e-01 \xe2\x86\x92 7.0000e-01</td>"),
            std::string::npos);
  // No held-out photos: no held-out row.
  f.in.photos.pop_back();
  EXPECT_EQ(BuildHtmlReport(f.in).find("holdout-loss"), std::string::npos);
}

TEST(HtmlReportTest, WritesAtomicallyAndReportsAnUnwritablePath) {
  Fixture f;
  TempDir dir("html-report");
  std::string error, text;
  ASSERT_TRUE(WriteHtmlReport(dir / "report.html", f.in, &error)) << error;
  ASSERT_TRUE(ReadFile(dir / "report.html", &text, &error));
  EXPECT_EQ(text, BuildHtmlReport(f.in));
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);  // no temporary left beside it
  EXPECT_FALSE(WriteHtmlReport(dir / "missing/report.html", f.in, &error));
  EXPECT_NE(error.find("missing/report.html"), std::string::npos) << error;
}

}  // namespace
}  // namespace ivory
