// The convergence plot of a fit: loss against iteration and against wall-clock seconds, log
// scale, one colour per run (for instance one per optimiser), written as a PNG and as an SVG that
// a person looks at. Drawn with Cairo, text in DejaVu Sans.
#ifndef IVORY_SOLVER_CONVERGENCE_PLOT_H_
#define IVORY_SOLVER_CONVERGENCE_PLOT_H_

#include <string>
#include <vector>

#include "data/image.h"
#include "model/rgb.h"

namespace ivory {

struct ConvergenceSeries {
  std::string label;  // e.g. "adam"; the legend says "adam train", "adam held-out"
  std::vector<double> iteration, seconds, train_loss;  // one entry per iteration
  // Empty, or one entry per iteration where NaN means "not evaluated at this iteration"
  // (held-out losses are typically evaluated every few iterations).
  std::vector<double> holdout_loss;
};

// [x0, x1) x [y0, y1), pixels.
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool Contains(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
};

// Where things are in the picture (exposed for tests and for whoever wants to annotate it).
struct ConvergencePlotLayout {
  int width = 0, height = 0;
  PixelRect iteration_plot;  // inside the axes of the left panel (loss vs iteration)
  PixelRect seconds_plot;    // inside the axes of the right panel (loss vs seconds)
  PixelRect legend;          // inside iteration_plot, in the corner the curves cross least
};

// The colour of series i (display values, exact multiples of 1/255 so that they survive 8 bits).
Rgb ConvergenceSeriesColor(int index);

// The layout WriteConvergencePlot uses for these series (they must be valid, see below).
ConvergencePlotLayout LayoutConvergencePlot(const std::vector<ConvergenceSeries>& series);

// Two panels side by side (1200 x 450): loss vs iteration and loss vs wall seconds, log10 y
// axis with decade ticks, train solid, held-out dashed in the same colour, a legend. Points that
// cannot be shown on a log axis (NaN, infinite, <= 0) are skipped and the line joins the points
// around them; a lone point is drawn as a dot. Returns false with *error naming the series when
// iteration, seconds and train_loss differ in length or holdout_loss is neither empty nor of that
// length, and naming `path` when it cannot be written. The picture is also available unwritten:
// RenderConvergencePlot draws the curves without anti-aliasing, so that their pixels have the
// series' exact colour (ConvergenceSeriesColor); text is anti-aliased.
bool RenderConvergencePlot(const std::vector<ConvergenceSeries>& series, Image* picture,
                           std::string* error);
// An 8-bit PNG of RenderConvergencePlot, atomically.
bool WriteConvergencePlot(const std::string& path, const std::vector<ConvergenceSeries>& series,
                          std::string* error);
// The same picture as an SVG document (1200 x 450 px, anti-aliased curves; Cairo writes the text
// as glyph outlines, so it needs no font to be shown), atomically. Same errors.
bool WriteConvergencePlotSvg(const std::string& path, const std::vector<ConvergenceSeries>& series,
                             std::string* error);

}  // namespace ivory

#endif  // IVORY_SOLVER_CONVERGENCE_PLOT_H_
