#include "solver/convergence_plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "tests/test_util.h"

namespace ivory {
namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

ConvergenceSeries Exponential(const std::string& label, int n, double start, double rate,
                              double seconds_per_iteration) {
  ConvergenceSeries s;
  s.label = label;
  for (int i = 0; i < n; ++i) {
    s.iteration.push_back(i);
    s.seconds.push_back(seconds_per_iteration * i);
    s.train_loss.push_back(start * std::exp(-rate * i));
  }
  return s;
}

Image ReadPng(const std::string& path) {
  Image img;
  std::string error;
  EXPECT_TRUE(ReadImageRaw(path, &img, &error)) << error;
  return img;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

bool HasColor(const Image& img, int x, int y, const Rgb& color) {
  for (int c = 0; c < 3; ++c) {
    if (std::lround(img.at(x, y, c) * 255.0) != std::lround(color[c] * 255.0)) return false;
  }
  return true;
}

// Pixels of exactly `color` in `area` but outside `exclude`: count and mean row per column band.
struct ColorStats {
  int count = 0;
  std::vector<double> band_mean_row;
  std::vector<int> band_count;
};
ColorStats Stats(const Image& img, const PixelRect& area, const PixelRect& exclude,
                 const Rgb& color, int bands) {
  ColorStats s;
  s.band_mean_row.assign(bands, 0.0);
  s.band_count.assign(bands, 0);
  for (int y = area.y0; y < area.y1; ++y) {
    for (int x = area.x0; x < area.x1; ++x) {
      if (exclude.Contains(x, y) || !HasColor(img, x, y, color)) continue;
      const int band = (x - area.x0) * bands / (area.x1 - area.x0);
      ++s.count;
      s.band_mean_row[band] += y;
      ++s.band_count[band];
    }
  }
  for (int b = 0; b < bands; ++b) {
    if (s.band_count[b] > 0) s.band_mean_row[b] /= s.band_count[b];
  }
  return s;
}

TEST(ConvergencePlotTest, PngHasTheSizeAndEverySeriesInBothPanels) {
  TempDir dir("convergence_plot");
  std::vector<ConvergenceSeries> series = {Exponential("adam", 200, 0.02, 0.02, 0.5),
                                           Exponential("lbfgs", 50, 0.03, 0.08, 2.0),
                                           Exponential("ncg", 80, 0.01, 0.01, 1.0)};
  const std::string path = dir / "convergence.png";
  std::string error;
  ASSERT_TRUE(WriteConvergencePlot(path, series, &error)) << error;
  const Image img = ReadPng(path);
  const ConvergencePlotLayout layout = LayoutConvergencePlot(series);
  ASSERT_EQ(img.width, layout.width);
  ASSERT_EQ(img.height, layout.height);
  EXPECT_EQ(img.width, 1200);
  EXPECT_EQ(img.height, 450);
  EXPECT_EQ(img.channels, 3);
  // The two plot areas lie in the left and the right half, the legend inside the first.
  EXPECT_LT(layout.iteration_plot.x1, 600);
  EXPECT_GE(layout.seconds_plot.x0, 600);
  EXPECT_TRUE(layout.iteration_plot.Contains(layout.legend.x0, layout.legend.y0));
  EXPECT_TRUE(layout.iteration_plot.Contains(layout.legend.x1 - 1, layout.legend.y1 - 1));
  for (int i = 0; i < 3; ++i) {
    const Rgb color = ConvergenceSeriesColor(i);
    EXPECT_GT(Stats(img, layout.iteration_plot, layout.legend, color, 1).count, 100) << i;
    EXPECT_GT(Stats(img, layout.seconds_plot, {}, color, 1).count, 100) << i;
    // The legend shows a sample of each colour too.
    EXPECT_GT(Stats(img, layout.legend, {}, color, 1).count, 20) << i;
  }
  // Distinct colours, none of them the background.
  for (int i = 0; i < 10; ++i) {
    EXPECT_LT(ConvergenceSeriesColor(i).minCoeff(), 0.95);
    for (int j = 0; j < i; ++j) {
      EXPECT_GT((ConvergenceSeriesColor(i) - ConvergenceSeriesColor(j)).abs().maxCoeff(), 0.1);
    }
  }
}

TEST(ConvergencePlotTest, DecreasingLossGoesDownIncreasingGoesUp) {
  for (bool decreasing : {true, false}) {
    std::vector<ConvergenceSeries> series = {
        Exponential("run", 100, decreasing ? 1.0 : 1e-3, decreasing ? 0.06 : -0.06, 0.25)};
    Image img;
    std::string error;
    ASSERT_TRUE(RenderConvergencePlot(series, &img, &error)) << error;
    const ConvergencePlotLayout layout = LayoutConvergencePlot(series);
    for (const PixelRect& area : {layout.iteration_plot, layout.seconds_plot}) {
      const int bands = 6;
      const ColorStats s = Stats(img, area, layout.legend, ConvergenceSeriesColor(0), bands);
      for (int b = 0; b < bands; ++b) ASSERT_GT(s.band_count[b], 0) << b;
      for (int b = 1; b < bands; ++b) {
        // Rows grow downwards: a decreasing loss has growing rows.
        if (decreasing) {
          EXPECT_GT(s.band_mean_row[b], s.band_mean_row[b - 1] + 10) << b;
        } else {
          EXPECT_LT(s.band_mean_row[b], s.band_mean_row[b - 1] - 10) << b;
        }
      }
    }
  }
}

TEST(ConvergencePlotTest, LossAxisIsLogarithmic) {
  // Two constant losses a decade apart on an axis of two decades ([1e-3, 1e-1]): their rows are
  // half the plot height apart, and the upper sits at log10(2e-2) of the way.
  ConvergenceSeries a = Exponential("a", 20, 2e-2, 0.0, 1.0);
  ConvergenceSeries b = Exponential("b", 20, 2e-3, 0.0, 1.0);
  Image img;
  std::string error;
  ASSERT_TRUE(RenderConvergencePlot({a, b}, &img, &error)) << error;
  const ConvergencePlotLayout layout = LayoutConvergencePlot({a, b});
  const PixelRect& area = layout.seconds_plot;
  const ColorStats sa = Stats(img, area, {}, ConvergenceSeriesColor(0), 1);
  const ColorStats sb = Stats(img, area, {}, ConvergenceSeriesColor(1), 1);
  ASSERT_GT(sa.count, 0);
  ASSERT_GT(sb.count, 0);
  const double h = area.y1 - area.y0;
  EXPECT_NEAR(sb.band_mean_row[0] - sa.band_mean_row[0], h / 2, 1.0);
  const double expected_a = area.y1 - (std::log10(2e-2) + 3) / 2 * h;
  // The mean row of a 2-pixel-wide horizontal line is its centre minus half a pixel.
  EXPECT_NEAR(sa.band_mean_row[0] + 0.5, expected_a, 1.0);
}

TEST(ConvergencePlotTest, HeldOutLossWithGapsEmptyOrAllNaN) {
  const ConvergenceSeries plain = Exponential("adam", 100, 0.05, 0.03, 1.0);
  ConvergenceSeries all_nan = plain;
  all_nan.holdout_loss.assign(plain.train_loss.size(), kNaN);
  ConvergenceSeries sparse = plain;
  sparse.holdout_loss.assign(plain.train_loss.size(), kNaN);
  for (size_t i = 0; i < sparse.holdout_loss.size(); i += 10) {
    sparse.holdout_loss[i] = 3.0 * plain.train_loss[i];  // above the train curve
  }
  Image img_plain, img_nan, img_sparse;
  std::string error;
  ASSERT_TRUE(RenderConvergencePlot({plain}, &img_plain, &error)) << error;
  ASSERT_TRUE(RenderConvergencePlot({all_nan}, &img_nan, &error)) << error;
  ASSERT_TRUE(RenderConvergencePlot({sparse}, &img_sparse, &error)) << error;
  // Nothing to show: the same picture as without a held-out series (no legend entry either).
  EXPECT_EQ(img_plain.pixels, img_nan.pixels);

  // The sparse held-out curve adds pixels of the series' colour above the train curve, in both
  // panels, joined across the NaN gaps (dashed: many runs, not 10 dots).
  const ConvergencePlotLayout layout = LayoutConvergencePlot({sparse});
  const Rgb color = ConvergenceSeriesColor(0);
  for (const PixelRect& area : {layout.iteration_plot, layout.seconds_plot}) {
    const int with = Stats(img_sparse, area, layout.legend, color, 1).count;
    const int without =
        Stats(img_plain, area, LayoutConvergencePlot({plain}).legend, color, 1).count;
    EXPECT_GT(with, without + 300) << with << " vs " << without;
  }
  EXPECT_NE(img_sparse.pixels, img_plain.pixels);
}

TEST(ConvergencePlotTest, SinglePointAndEmptyInputs) {
  TempDir dir("convergence_plot");
  ConvergenceSeries one = Exponential("one", 1, 0.1, 0.0, 0.0);
  one.holdout_loss = {0.2};
  std::string error;
  ASSERT_TRUE(WriteConvergencePlot(dir / "one.png", {one}, &error)) << error;
  const Image img = ReadPng(dir / "one.png");
  const ConvergencePlotLayout layout = LayoutConvergencePlot({one});
  EXPECT_GT(Stats(img, layout.iteration_plot, layout.legend, ConvergenceSeriesColor(0), 1).count,
            10);
  EXPECT_GT(Stats(img, layout.seconds_plot, {}, ConvergenceSeriesColor(0), 1).count, 10);

  ASSERT_TRUE(WriteConvergencePlot(dir / "none.png", {}, &error)) << error;
  EXPECT_EQ(ReadPng(dir / "none.png").width, 1200);
  ConvergenceSeries bad_values = Exponential("bad", 5, 0.1, 0.1, 1.0);
  bad_values.train_loss = {kNaN, 0.0, -1.0, std::numeric_limits<double>::infinity(), kNaN};
  ASSERT_TRUE(WriteConvergencePlot(dir / "bad.png", {bad_values}, &error)) << error;
  ConvergenceSeries empty;
  ASSERT_TRUE(WriteConvergencePlot(dir / "empty.png", {empty}, &error)) << error;
  // Many decades and huge iteration counts still render.
  ConvergenceSeries wide = Exponential("wide", 1000, 1e3, 0.05, 1e4);
  ASSERT_TRUE(WriteConvergencePlot(dir / "wide.png", {wide}, &error)) << error;
}

TEST(ConvergencePlotTest, SvgHasTheSizeTheCurvesAndTheLegendText) {
  TempDir dir("convergence_plot");
  ConvergenceSeries adam = Exponential("a", 100, 0.05, 0.03, 1.0);
  adam.holdout_loss.assign(adam.train_loss.size(), kNaN);
  for (size_t i = 0; i < adam.holdout_loss.size(); i += 10) {
    adam.holdout_loss[i] = 2.0 * adam.train_loss[i];
  }
  ConvergenceSeries lbfgs = Exponential("lbfgs", 40, 0.03, 0.08, 2.0);
  std::string error;
  ASSERT_TRUE(WriteConvergencePlotSvg(dir / "short.svg", {adam, lbfgs}, &error)) << error;
  const std::string svg = ReadText(dir / "short.svg");
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u) << svg.substr(0, 100);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("width=\"1200px\" height=\"450px\" viewBox=\"0 0 1200 450\""),
            std::string::npos)
      << svg.substr(0, 400);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  // Both series' colours are stroked (Cairo writes colours as percentages), the held-out curve
  // and its legend sample dashed 9 on, 6 off.
  EXPECT_NE(svg.find("stroke:rgb(12.156863%,46.666667%,70.588235%)"), std::string::npos);
  EXPECT_NE(svg.find("stroke:rgb(100%,49.803922%,5.490196%)"), std::string::npos);
  EXPECT_EQ(Count(svg, "stroke-dasharray:9,6"), 3) << "two panels and the legend";

  // Cairo writes text as glyph outlines, one <use> of a glyph symbol per character drawn: a
  // label 9 characters longer adds exactly 9 of them, in the legend (the one place labels go).
  adam.label = "abcdefghij";
  ASSERT_TRUE(WriteConvergencePlotSvg(dir / "long.svg", {adam, lbfgs}, &error)) << error;
  const std::string longer = ReadText(dir / "long.svg");
  const std::string glyph_use = "<use xlink:href=\"#glyph";
  EXPECT_GT(Count(svg, glyph_use), 50);
  EXPECT_EQ(Count(longer, glyph_use) - Count(svg, glyph_use), 2 * 9)
      << "\"abcdefghij train\" and \"abcdefghij held-out\"";

  // Errors name the file, and nothing is left behind.
  ConvergenceSeries bad = lbfgs;
  bad.iteration.pop_back();
  EXPECT_FALSE(WriteConvergencePlotSvg(dir / "bad.svg", {bad}, &error));
  EXPECT_NE(error.find("bad.svg"), std::string::npos) << error;
  EXPECT_NE(error.find("lbfgs"), std::string::npos) << error;
  const std::string unwritable = dir / "missing/folder/c.svg";
  EXPECT_FALSE(WriteConvergencePlotSvg(unwritable, {lbfgs}, &error));
  EXPECT_NE(error.find(unwritable), std::string::npos) << error;
}

TEST(ConvergencePlotTest, Errors) {
  TempDir dir("convergence_plot");
  ConvergenceSeries s = Exponential("lbfgs", 10, 0.1, 0.1, 1.0);
  s.seconds.pop_back();
  std::string error;
  EXPECT_FALSE(WriteConvergencePlot(dir / "a.png", {s}, &error));
  EXPECT_NE(error.find("lbfgs"), std::string::npos) << error;
  EXPECT_NE(error.find("a.png"), std::string::npos) << error;
  s = Exponential("adam", 10, 0.1, 0.1, 1.0);
  s.holdout_loss = {0.1, 0.2};
  EXPECT_FALSE(WriteConvergencePlot(dir / "b.png", {s}, &error));
  EXPECT_NE(error.find("held-out"), std::string::npos) << error;
  const std::string unwritable = dir / "missing/folder/c.png";
  EXPECT_FALSE(WriteConvergencePlot(unwritable, {Exponential("x", 3, 1, 1, 1)}, &error));
  EXPECT_NE(error.find(unwritable), std::string::npos) << error;
}

}  // namespace
}  // namespace ivory
