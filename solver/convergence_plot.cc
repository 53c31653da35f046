#include "solver/convergence_plot.h"

#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <utility>

#include "data/file_util.h"

namespace ivory {
namespace {

// ---------------------------------------------------------------------------------------------
// Geometry and style.

constexpr int kWidth = 1200;
constexpr int kHeight = 450;
constexpr int kPanelWidth = kWidth / 2;
constexpr int kMarginLeft = 84, kMarginRight = 20, kMarginTop = 40, kMarginBottom = 62;
constexpr const char* kFontFamily = "DejaVu Sans";
constexpr double kFontSize = 15.0;  // pixels (the em size)
constexpr int kTextHeight = 14;     // the vertical room a line of labels takes
constexpr double kLineWidth = 2.0;
const double kDash[2] = {9.0, 6.0};  // on, off
constexpr int kSpill = 4;
constexpr int kLegendSample = 34;  // length of the line sample in the legend
constexpr int kLegendRow = 22;
constexpr int kLegendPad = 8;

const Rgb kBackground = Rgb::Constant(1.0);
const Rgb kInk = Rgb::Constant(0.15);
const Rgb kGrid = Rgb::Constant(0.9);
const Rgb kMinorGrid = Rgb::Constant(0.96);
const Rgb kFrameColor = Rgb::Constant(0.35);

using SurfacePtr = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;
using ContextPtr = std::unique_ptr<cairo_t, decltype(&cairo_destroy)>;

// The same font and unhinted metrics on every surface, so that the PNG, the SVG and the layout
// (measured on a scratch surface) agree on every text width.
void SetFont(cairo_t* cr) {
  cairo_select_font_face(cr, kFontFamily, CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, kFontSize);
  cairo_font_options_t* options = cairo_font_options_create();
  cairo_font_options_set_hint_metrics(options, CAIRO_HINT_METRICS_OFF);
  cairo_font_options_set_hint_style(options, CAIRO_HINT_STYLE_NONE);
  cairo_font_options_set_antialias(options, CAIRO_ANTIALIAS_GRAY);
  cairo_set_font_options(cr, options);
  cairo_font_options_destroy(options);
}

double TextWidth(cairo_t* cr, const std::string& s) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  return e.x_advance;
}

// Height of the digits and capitals above the baseline, for centring labels on ticks.
double CapHeight(cairo_t* cr) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, "0", &e);
  return -e.y_bearing;
}

void SetColor(cairo_t* cr, const Rgb& c) { cairo_set_source_rgb(cr, c[0], c[1], c[2]); }

// Text whose baseline starts at x - align * width (align 0: left, 0.5: centred, 1: right).
void ShowText(cairo_t* cr, const std::string& s, double x, double baseline, double align,
              const Rgb& c) {
  SetColor(cr, c);
  cairo_move_to(cr, x - align * TextWidth(cr, s), baseline);
  cairo_show_text(cr, s.c_str());
  cairo_new_path(cr);
}

// Rectangles on whole pixels are filled exactly (no blending at their edges) on image surfaces.
void FillRect(cairo_t* cr, const PixelRect& r, const Rgb& c) {
  SetColor(cr, c);
  cairo_rectangle(cr, r.x0, r.y0, r.x1 - r.x0, r.y1 - r.y0);
  cairo_fill(cr);
}

// One-pixel outline just inside r.
void Frame(cairo_t* cr, const PixelRect& r, const Rgb& c) {
  FillRect(cr, {r.x0, r.y0, r.x1, r.y0 + 1}, c);
  FillRect(cr, {r.x0, r.y1 - 1, r.x1, r.y1}, c);
  FillRect(cr, {r.x0, r.y0, r.x0 + 1, r.y1}, c);
  FillRect(cr, {r.x1 - 1, r.y0, r.x1, r.y1}, c);
}

void Clip(cairo_t* cr, const PixelRect& r) {
  cairo_rectangle(cr, r.x0, r.y0, r.x1 - r.x0, r.y1 - r.y0);
  cairo_clip(cr);
}

// ---------------------------------------------------------------------------------------------
// Axes.

bool Showable(double v) { return std::isfinite(v) && v > 0; }

struct Axis {
  double lo = 0, hi = 1;  // data range (linear), or decades (log10) for the loss axis
};

// Decades spanned by every showable loss: [floor(log10 min), ceil(log10 max)], at least one.
Axis LossAxis(const std::vector<ConvergenceSeries>& series) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const ConvergenceSeries& s : series) {
    for (const auto* v : {&s.train_loss, &s.holdout_loss}) {
      for (double x : *v) {
        if (!Showable(x)) continue;
        lo = std::min(lo, std::log10(x));
        hi = std::max(hi, std::log10(x));
      }
    }
  }
  if (!(lo <= hi)) return {-3, 0};
  // The tolerance keeps an exact power of ten (whose log10 may be off by an ulp) on its decade.
  Axis a{std::floor(lo + 1e-9), std::ceil(hi - 1e-9)};
  if (a.hi <= a.lo) a.hi = a.lo + 1;
  return a;
}

// Range of the x values at the points that are drawn, padded by 2% so that end points and dots
// are not cut by the frame.
Axis XAxis(const std::vector<ConvergenceSeries>& series, bool seconds) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const ConvergenceSeries& s : series) {
    const std::vector<double>& x = seconds ? s.seconds : s.iteration;
    for (size_t i = 0; i < x.size(); ++i) {
      const bool shown =
          Showable(s.train_loss[i]) || (!s.holdout_loss.empty() && Showable(s.holdout_loss[i]));
      if (!shown || !std::isfinite(x[i])) continue;
      lo = std::min(lo, x[i]);
      hi = std::max(hi, x[i]);
    }
  }
  if (!(lo <= hi)) return {0, 1};
  if (hi - lo <= 0) {
    const double half = std::max(0.5, 0.05 * std::abs(lo));
    return {lo - half, hi + half};
  }
  const double pad = 0.02 * (hi - lo);
  return {lo - pad, hi + pad};
}

// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `target` intervals.
double NiceStep(double range, int target) {
  const double rough = range / target;
  const double mag = std::pow(10.0, std::floor(std::log10(rough)));
  const double norm = rough / mag;
  return (norm < 1.5 ? 1 : norm < 3 ? 2 : norm < 7 ? 5 : 10) * mag;
}

std::string FormatTick(double v, double step) {
  char buf[32];
  if (std::abs(v) < 0.5 * step) v = 0;  // no "-0" or "1e-17"
  if (std::abs(v) >= 1e6 || (v != 0 && std::abs(v) < 1e-4)) {
    std::snprintf(buf, sizeof(buf), "%.3g", v);
  } else {
    const int decimals = std::max(0, -static_cast<int>(std::floor(std::log10(step) + 1e-9)));
    std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  }
  return buf;
}

std::string FormatDecade(int d) {
  switch (d) {
    case -2:
      return "0.01";
    case -1:
      return "0.1";
    case 0:
      return "1";
    case 1:
      return "10";
    case 2:
      return "100";
    default:
      return "1e" + std::to_string(d);
  }
}

PixelRect PlotArea(int panel) {
  const int left = panel * kPanelWidth;
  return {left + kMarginLeft, kMarginTop, left + kPanelWidth - kMarginRight,
          kHeight - kMarginBottom};
}

struct Mapping {
  PixelRect area;
  Axis x, y;
  double X(double v) const { return area.x0 + (v - x.lo) / (x.hi - x.lo) * (area.x1 - area.x0); }
  double Y(double loss) const {
    return area.y1 - (std::log10(loss) - y.lo) / (y.hi - y.lo) * (area.y1 - area.y0);
  }
};

// The drawable points of one curve, in pixels.
std::vector<std::pair<double, double>> CurvePoints(const Mapping& m, const std::vector<double>& x,
                                                   const std::vector<double>& loss) {
  std::vector<std::pair<double, double>> points;
  for (size_t i = 0; i < loss.size(); ++i) {
    if (Showable(loss[i]) && std::isfinite(x[i])) points.emplace_back(m.X(x[i]), m.Y(loss[i]));
  }
  return points;
}

bool HasHoldout(const ConvergenceSeries& s) {
  return std::any_of(s.holdout_loss.begin(), s.holdout_loss.end(), Showable);
}

std::string SeriesName(const ConvergenceSeries& s, size_t index) {
  return s.label.empty() ? "series " + std::to_string(index) : s.label;
}

std::vector<std::string> LegendEntries(const std::vector<ConvergenceSeries>& series) {
  std::vector<std::string> entries;
  for (size_t i = 0; i < series.size(); ++i) {
    entries.push_back(SeriesName(series[i], i) + " train");
    if (HasHoldout(series[i])) entries.push_back(SeriesName(series[i], i) + " held-out");
  }
  return entries;
}

bool CheckSeries(const std::vector<ConvergenceSeries>& series, std::string* error) {
  for (size_t i = 0; i < series.size(); ++i) {
    const ConvergenceSeries& s = series[i];
    const size_t n = s.train_loss.size();
    if (s.iteration.size() != n || s.seconds.size() != n ||
        (!s.holdout_loss.empty() && s.holdout_loss.size() != n)) {
      *error = "convergence series " + std::to_string(i) + " (\"" + s.label +
               "\"): " + std::to_string(s.iteration.size()) + " iterations, " +
               std::to_string(s.seconds.size()) + " times, " + std::to_string(n) +
               " train losses, " + std::to_string(s.holdout_loss.size()) +
               " held-out losses (held-out must be empty or match)";
      return false;
    }
  }
  return true;
}

// A polyline of width kLineWidth with round caps and joins, dashed or solid.
void StrokeCurve(cairo_t* cr, const std::vector<std::pair<double, double>>& points, bool dashed) {
  if (points.size() < 2) return;
  cairo_move_to(cr, points[0].first, points[0].second);
  for (size_t i = 1; i < points.size(); ++i) cairo_line_to(cr, points[i].first, points[i].second);
  cairo_set_dash(cr, kDash, dashed ? 2 : 0, 0.0);
  cairo_stroke(cr);
  cairo_set_dash(cr, nullptr, 0, 0.0);
}

void Dot(cairo_t* cr, double x, double y, double radius) {
  cairo_new_sub_path(cr);
  cairo_arc(cr, x, y, radius, 0, 2 * M_PI);
  cairo_fill(cr);
}

// Draws the whole picture on `cr` (kWidth x kHeight user units, one per pixel). With
// `exact_curves` the curves and their legend samples are not anti-aliased, so that an image
// surface shows them in the series' exact colours.
void DrawConvergencePlot(cairo_t* cr, const std::vector<ConvergenceSeries>& series,
                         const ConvergencePlotLayout& layout, bool exact_curves) {
  SetFont(cr);
  const double cap = CapHeight(cr);
  cairo_set_line_width(cr, kLineWidth);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  FillRect(cr, {0, 0, layout.width, layout.height}, kBackground);
  const Axis loss_axis = LossAxis(series);
  const cairo_antialias_t curve_antialias =
      exact_curves ? CAIRO_ANTIALIAS_NONE : CAIRO_ANTIALIAS_DEFAULT;

  for (int panel = 0; panel < 2; ++panel) {
    const bool seconds = panel == 1;
    const Mapping map{panel == 0 ? layout.iteration_plot : layout.seconds_plot,
                      XAxis(series, seconds), loss_axis};
    const PixelRect& area = map.area;

    // Grid: every decade, and 2..9 times it when there are few decades.
    const int decades = static_cast<int>(std::lround(loss_axis.hi - loss_axis.lo));
    const int label_every = std::max(1, (decades + 7) / 8);
    cairo_save(cr);
    Clip(cr, area);
    if (decades <= 4) {
      for (int d = static_cast<int>(loss_axis.lo); d < static_cast<int>(loss_axis.hi); ++d) {
        for (int k = 2; k <= 9; ++k) {
          const int y = static_cast<int>(std::floor(map.Y(k * std::pow(10.0, d))));
          FillRect(cr, {area.x0, y, area.x1, y + 1}, kMinorGrid);
        }
      }
    }
    for (int d = static_cast<int>(loss_axis.lo); d <= static_cast<int>(loss_axis.hi); ++d) {
      const int y = std::min(area.y1 - 1, static_cast<int>(std::floor(map.Y(std::pow(10.0, d)))));
      FillRect(cr, {area.x0, y, area.x1, y + 1}, kGrid);
    }
    // Iterations are whole numbers: no ticks between them.
    const double step = std::max(seconds ? 0.0 : 1.0, NiceStep(map.x.hi - map.x.lo, 6));
    std::vector<double> xticks;
    for (double v = std::ceil(map.x.lo / step) * step; v <= map.x.hi + 1e-9 * step; v += step) {
      xticks.push_back(v);
    }
    for (double v : xticks) {
      const int x = static_cast<int>(std::floor(map.X(v)));
      FillRect(cr, {x, area.y0, x + 1, area.y1}, kGrid);
    }
    cairo_restore(cr);

    // Curves: held-out first, so that the solid train line stays on top. They may spill a few
    // pixels past the frame, so that a point on the decade at the edge is seen whole.
    cairo_save(cr);
    Clip(cr, {area.x0 - kSpill, area.y0 - kSpill, area.x1 + kSpill, area.y1 + kSpill});
    cairo_set_antialias(cr, curve_antialias);
    for (size_t si = 0; si < series.size(); ++si) {
      const ConvergenceSeries& s = series[si];
      if (s.holdout_loss.empty()) continue;
      SetColor(cr, ConvergenceSeriesColor(static_cast<int>(si)));
      const auto points = CurvePoints(map, seconds ? s.seconds : s.iteration, s.holdout_loss);
      StrokeCurve(cr, points, /*dashed=*/true);
      // Held-out losses are sparse: mark where they were evaluated.
      if (points.size() <= 60) {
        for (const auto& p : points) Dot(cr, p.first, p.second, 2.5);
      }
    }
    for (size_t si = 0; si < series.size(); ++si) {
      const ConvergenceSeries& s = series[si];
      SetColor(cr, ConvergenceSeriesColor(static_cast<int>(si)));
      const auto points = CurvePoints(map, seconds ? s.seconds : s.iteration, s.train_loss);
      if (points.size() == 1) Dot(cr, points[0].first, points[0].second, 3.0);
      StrokeCurve(cr, points, /*dashed=*/false);
    }
    cairo_restore(cr);

    // Frame, ticks and labels.
    Frame(cr, {area.x0 - 1, area.y0 - 1, area.x1 + 1, area.y1 + 1}, kFrameColor);
    for (int d = static_cast<int>(loss_axis.lo); d <= static_cast<int>(loss_axis.hi); ++d) {
      const int y = std::min(area.y1 - 1, static_cast<int>(std::floor(map.Y(std::pow(10.0, d)))));
      FillRect(cr, {area.x0 - 7, y, area.x0 - 1, y + 1}, kInk);
      if ((d - static_cast<int>(loss_axis.lo)) % label_every != 0) continue;
      ShowText(cr, FormatDecade(d), area.x0 - 11, y + 0.5 + cap / 2, 1.0, kInk);
    }
    if (decades <= 4) {
      for (int d = static_cast<int>(loss_axis.lo); d < static_cast<int>(loss_axis.hi); ++d) {
        for (int k = 2; k <= 9; ++k) {
          const int y = static_cast<int>(std::floor(map.Y(k * std::pow(10.0, d))));
          FillRect(cr, {area.x0 - 4, y, area.x0 - 1, y + 1}, kInk);
        }
      }
    }
    for (double v : xticks) {
      const int x = static_cast<int>(std::floor(map.X(v)));
      FillRect(cr, {x, area.y1 + 1, x + 1, area.y1 + 7}, kInk);
      ShowText(cr, FormatTick(v, step), x + 0.5, area.y1 + 11 + cap, 0.5, kInk);
    }
    const double centre = 0.5 * (area.x0 + area.x1);
    ShowText(cr, seconds ? "wall time (s)" : "iteration", centre,
             area.y1 + 11 + kTextHeight + 10 + cap, 0.5, kInk);
    ShowText(cr, seconds ? "loss vs wall time" : "loss vs iteration", centre, 12 + cap, 0.5, kInk);
  }

  // Legend.
  const std::vector<std::string> entries = LegendEntries(series);
  if (entries.empty()) return;
  const PixelRect& r = layout.legend;
  FillRect(cr, r, kBackground);
  Frame(cr, r, kFrameColor);
  cairo_save(cr);
  Clip(cr, {r.x0 + 1, r.y0 + 1, r.x1 - 1, r.y1 - 1});
  int row = 0;
  for (size_t si = 0; si < series.size(); ++si) {
    const Rgb color = ConvergenceSeriesColor(static_cast<int>(si));
    for (int holdout = 0; holdout < (HasHoldout(series[si]) ? 2 : 1); ++holdout) {
      const double line_y = r.y0 + kLegendPad + row * kLegendRow + kTextHeight / 2.0;
      const double x0 = r.x0 + kLegendPad, x1 = x0 + kLegendSample;
      cairo_set_antialias(cr, curve_antialias);
      SetColor(cr, color);
      StrokeCurve(cr, {{x0, line_y}, {x1, line_y}}, holdout != 0);
      cairo_set_antialias(cr, CAIRO_ANTIALIAS_DEFAULT);
      ShowText(cr, entries[row], x1 + kLegendPad, line_y + cap / 2, 0.0, kInk);
      ++row;
    }
  }
  cairo_restore(cr);
}

std::string CairoError(cairo_status_t status) {
  return std::string("cairo: ") + cairo_status_to_string(status);
}

cairo_status_t AppendToString(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

Rgb ConvergenceSeriesColor(int index) {
  // Tableau 10, as bytes.
  static const int kPalette[10][3] = {
      {31, 119, 180}, {255, 127, 14},  {44, 160, 44},   {214, 39, 40},  {148, 103, 189},
      {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
  const int* c = kPalette[((index % 10) + 10) % 10];
  return Rgb(c[0], c[1], c[2]) / 255.0;
}

ConvergencePlotLayout LayoutConvergencePlot(const std::vector<ConvergenceSeries>& series) {
  ConvergencePlotLayout layout;
  layout.width = kWidth;
  layout.height = kHeight;
  layout.iteration_plot = PlotArea(0);
  layout.seconds_plot = PlotArea(1);

  // Text widths from the font the picture is drawn with, measured on a scratch surface.
  const std::vector<std::string> entries = LegendEntries(series);
  SurfacePtr scratch(cairo_image_surface_create(CAIRO_FORMAT_RGB24, 1, 1), &cairo_surface_destroy);
  ContextPtr cr(cairo_create(scratch.get()), &cairo_destroy);
  SetFont(cr.get());
  double text_width = 0;
  for (const std::string& e : entries) text_width = std::max(text_width, TextWidth(cr.get(), e));
  const PixelRect& area = layout.iteration_plot;
  const int w =
      std::min(area.x1 - area.x0 - 2 * kLegendPad, 2 * kLegendPad + kLegendSample + kLegendPad +
                                                       static_cast<int>(std::ceil(text_width)));
  const int h = std::min(area.y1 - area.y0 - 2 * kLegendPad,
                         2 * kLegendPad + static_cast<int>(entries.size()) * kLegendRow - 8);
  // Candidate corners, in order of preference (curves that decrease leave the top right empty).
  const int m = kLegendPad;
  const PixelRect corners[4] = {
      {area.x1 - m - w, area.y0 + m, area.x1 - m, area.y0 + m + h},   // top right
      {area.x0 + m, area.y1 - m - h, area.x0 + m + w, area.y1 - m},   // bottom left
      {area.x0 + m, area.y0 + m, area.x0 + m + w, area.y0 + m + h},   // top left
      {area.x1 - m - w, area.y1 - m - h, area.x1 - m, area.y1 - m}};  // bottom right
  // Count how much of the curves (sampled every 2 px) each corner would hide.
  Mapping map{area, XAxis(series, false), LossAxis(series)};
  int hidden[4] = {0, 0, 0, 0};
  for (const ConvergenceSeries& s : series) {
    for (const auto* loss : {&s.train_loss, &s.holdout_loss}) {
      if (loss->empty()) continue;
      const auto points = CurvePoints(map, s.iteration, *loss);
      for (size_t i = 0; i < points.size(); ++i) {
        const auto& a = points[i];
        const auto& b = i + 1 < points.size() ? points[i + 1] : points[i];
        const double len = std::hypot(b.first - a.first, b.second - a.second);
        const int steps = 1 + static_cast<int>(len / 2);
        for (int k = 0; k < steps; ++k) {
          const double t = double(k) / steps;
          const int x = static_cast<int>(a.first + t * (b.first - a.first));
          const int y = static_cast<int>(a.second + t * (b.second - a.second));
          for (int c = 0; c < 4; ++c) hidden[c] += corners[c].Contains(x, y);
        }
      }
    }
  }
  const int best = static_cast<int>(std::min_element(hidden, hidden + 4) - hidden);
  layout.legend = corners[best];
  return layout;
}

bool RenderConvergencePlot(const std::vector<ConvergenceSeries>& series, Image* picture,
                           std::string* error) {
  if (!CheckSeries(series, error)) return false;
  const ConvergencePlotLayout layout = LayoutConvergencePlot(series);
  SurfacePtr surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, layout.width, layout.height),
                     &cairo_surface_destroy);
  ContextPtr cr(cairo_create(surface.get()), &cairo_destroy);
  DrawConvergencePlot(cr.get(), series, layout, /*exact_curves=*/true);
  cairo_surface_flush(surface.get());
  if (cairo_status(cr.get()) != CAIRO_STATUS_SUCCESS) {
    *error = CairoError(cairo_status(cr.get()));
    return false;
  }
  // RGB24: one native-endian 32-bit word per pixel, 0x00RRGGBB.
  const unsigned char* data = cairo_image_surface_get_data(surface.get());
  const int stride = cairo_image_surface_get_stride(surface.get());
  Image img(layout.width, layout.height, 3);
  for (int y = 0; y < img.height; ++y) {
    const auto* row = reinterpret_cast<const uint32_t*>(data + size_t(y) * stride);
    for (int x = 0; x < img.width; ++x) {
      for (int c = 0; c < 3; ++c) img.at(x, y, c) = ((row[x] >> (16 - 8 * c)) & 0xFF) / 255.f;
    }
  }
  *picture = std::move(img);
  return true;
}

bool WriteConvergencePlot(const std::string& path, const std::vector<ConvergenceSeries>& series,
                          std::string* error) {
  Image picture;
  if (!RenderConvergencePlot(series, &picture, error)) {
    *error = "cannot write " + path + ": " + *error;
    return false;
  }
  // The surface holds display values: written as they are, not sRGB-encoded again.
  return WriteMaskPng(path, picture, error);
}

bool WriteConvergencePlotSvg(const std::string& path, const std::vector<ConvergenceSeries>& series,
                             std::string* error) {
  if (!CheckSeries(series, error)) {
    *error = "cannot write " + path + ": " + *error;
    return false;
  }
  const ConvergencePlotLayout layout = LayoutConvergencePlot(series);
  std::string svg;
  {
    SurfacePtr surface(
        cairo_svg_surface_create_for_stream(&AppendToString, &svg, layout.width, layout.height),
        &cairo_surface_destroy);
    // One SVG unit per pixel of the PNG (Cairo's default unit is the point).
    cairo_svg_surface_set_document_unit(surface.get(), CAIRO_SVG_UNIT_PX);
    ContextPtr cr(cairo_create(surface.get()), &cairo_destroy);
    DrawConvergencePlot(cr.get(), series, layout, /*exact_curves=*/false);
    cairo_status_t status = cairo_status(cr.get());
    cairo_surface_finish(surface.get());
    if (status == CAIRO_STATUS_SUCCESS) status = cairo_surface_status(surface.get());
    if (status != CAIRO_STATUS_SUCCESS) {
      *error = "cannot write " + path + ": " + CairoError(status);
      return false;
    }
  }
  return WriteFileAtomic(path, svg, error);
}

}  // namespace ivory
