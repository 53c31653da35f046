#include "solver/convergence_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <utility>

namespace ivory {
namespace {

// ---------------------------------------------------------------------------------------------
// A 5x7 bitmap font for ASCII 32..126 (the classic HD44780-style glyphs): five columns per
// glyph, bit 0 the top row. g, j, p, q and y are redrawn below with descenders (rows 7 and 8),
// since without one "g" reads as "9".
const uint8_t kFont[95][5] = {
    {0x00, 0x00, 0x00, 0x00, 0x00},  // ' '
    {0x00, 0x00, 0x5F, 0x00, 0x00},  // !
    {0x00, 0x07, 0x00, 0x07, 0x00},  // "
    {0x14, 0x7F, 0x14, 0x7F, 0x14},  // #
    {0x24, 0x2A, 0x7F, 0x2A, 0x12},  // $
    {0x23, 0x13, 0x08, 0x64, 0x62},  // %
    {0x36, 0x49, 0x55, 0x22, 0x50},  // &
    {0x00, 0x05, 0x03, 0x00, 0x00},  // '
    {0x00, 0x1C, 0x22, 0x41, 0x00},  // (
    {0x00, 0x41, 0x22, 0x1C, 0x00},  // )
    {0x08, 0x2A, 0x1C, 0x2A, 0x08},  // *
    {0x08, 0x08, 0x3E, 0x08, 0x08},  // +
    {0x00, 0x50, 0x30, 0x00, 0x00},  // ,
    {0x08, 0x08, 0x08, 0x08, 0x08},  // -
    {0x00, 0x60, 0x60, 0x00, 0x00},  // .
    {0x20, 0x10, 0x08, 0x04, 0x02},  // /
    {0x3E, 0x51, 0x49, 0x45, 0x3E},  // 0
    {0x00, 0x42, 0x7F, 0x40, 0x00},  // 1
    {0x42, 0x61, 0x51, 0x49, 0x46},  // 2
    {0x21, 0x41, 0x45, 0x4B, 0x31},  // 3
    {0x18, 0x14, 0x12, 0x7F, 0x10},  // 4
    {0x27, 0x45, 0x45, 0x45, 0x39},  // 5
    {0x3C, 0x4A, 0x49, 0x49, 0x30},  // 6
    {0x01, 0x71, 0x09, 0x05, 0x03},  // 7
    {0x36, 0x49, 0x49, 0x49, 0x36},  // 8
    {0x06, 0x49, 0x49, 0x29, 0x1E},  // 9
    {0x00, 0x36, 0x36, 0x00, 0x00},  // :
    {0x00, 0x56, 0x36, 0x00, 0x00},  // ;
    {0x08, 0x14, 0x22, 0x41, 0x00},  // <
    {0x14, 0x14, 0x14, 0x14, 0x14},  // =
    {0x00, 0x41, 0x22, 0x14, 0x08},  // >
    {0x02, 0x01, 0x51, 0x09, 0x06},  // ?
    {0x32, 0x49, 0x79, 0x41, 0x3E},  // @
    {0x7E, 0x11, 0x11, 0x11, 0x7E},  // A
    {0x7F, 0x49, 0x49, 0x49, 0x36},  // B
    {0x3E, 0x41, 0x41, 0x41, 0x22},  // C
    {0x7F, 0x41, 0x41, 0x22, 0x1C},  // D
    {0x7F, 0x49, 0x49, 0x49, 0x41},  // E
    {0x7F, 0x09, 0x09, 0x09, 0x01},  // F
    {0x3E, 0x41, 0x49, 0x49, 0x7A},  // G
    {0x7F, 0x08, 0x08, 0x08, 0x7F},  // H
    {0x00, 0x41, 0x7F, 0x41, 0x00},  // I
    {0x20, 0x40, 0x41, 0x3F, 0x01},  // J
    {0x7F, 0x08, 0x14, 0x22, 0x41},  // K
    {0x7F, 0x40, 0x40, 0x40, 0x40},  // L
    {0x7F, 0x02, 0x0C, 0x02, 0x7F},  // M
    {0x7F, 0x04, 0x08, 0x10, 0x7F},  // N
    {0x3E, 0x41, 0x41, 0x41, 0x3E},  // O
    {0x7F, 0x09, 0x09, 0x09, 0x06},  // P
    {0x3E, 0x41, 0x51, 0x21, 0x5E},  // Q
    {0x7F, 0x09, 0x19, 0x29, 0x46},  // R
    {0x46, 0x49, 0x49, 0x49, 0x31},  // S
    {0x01, 0x01, 0x7F, 0x01, 0x01},  // T
    {0x3F, 0x40, 0x40, 0x40, 0x3F},  // U
    {0x1F, 0x20, 0x40, 0x20, 0x1F},  // V
    {0x3F, 0x40, 0x38, 0x40, 0x3F},  // W
    {0x63, 0x14, 0x08, 0x14, 0x63},  // X
    {0x07, 0x08, 0x70, 0x08, 0x07},  // Y
    {0x61, 0x51, 0x49, 0x45, 0x43},  // Z
    {0x00, 0x7F, 0x41, 0x41, 0x00},  // [
    {0x02, 0x04, 0x08, 0x10, 0x20},  // backslash
    {0x00, 0x41, 0x41, 0x7F, 0x00},  // ]
    {0x04, 0x02, 0x01, 0x02, 0x04},  // ^
    {0x40, 0x40, 0x40, 0x40, 0x40},  // _
    {0x00, 0x01, 0x02, 0x04, 0x00},  // `
    {0x20, 0x54, 0x54, 0x54, 0x78},  // a
    {0x7F, 0x48, 0x44, 0x44, 0x38},  // b
    {0x38, 0x44, 0x44, 0x44, 0x20},  // c
    {0x38, 0x44, 0x44, 0x48, 0x7F},  // d
    {0x38, 0x54, 0x54, 0x54, 0x18},  // e
    {0x08, 0x7E, 0x09, 0x01, 0x02},  // f
    {0x08, 0x14, 0x54, 0x54, 0x3C},  // g
    {0x7F, 0x08, 0x04, 0x04, 0x78},  // h
    {0x00, 0x44, 0x7D, 0x40, 0x00},  // i
    {0x20, 0x40, 0x44, 0x3D, 0x00},  // j
    {0x7F, 0x10, 0x28, 0x44, 0x00},  // k
    {0x00, 0x41, 0x7F, 0x40, 0x00},  // l
    {0x7C, 0x04, 0x18, 0x04, 0x78},  // m
    {0x7C, 0x08, 0x04, 0x04, 0x78},  // n
    {0x38, 0x44, 0x44, 0x44, 0x38},  // o
    {0x7C, 0x14, 0x14, 0x14, 0x08},  // p
    {0x08, 0x14, 0x14, 0x18, 0x7C},  // q
    {0x7C, 0x08, 0x04, 0x04, 0x08},  // r
    {0x48, 0x54, 0x54, 0x54, 0x20},  // s
    {0x04, 0x3F, 0x44, 0x40, 0x20},  // t
    {0x3C, 0x40, 0x40, 0x20, 0x7C},  // u
    {0x1C, 0x20, 0x40, 0x20, 0x1C},  // v
    {0x3C, 0x40, 0x30, 0x40, 0x3C},  // w
    {0x44, 0x28, 0x10, 0x28, 0x44},  // x
    {0x0C, 0x50, 0x50, 0x50, 0x3C},  // y
    {0x44, 0x64, 0x54, 0x4C, 0x44},  // z
    {0x00, 0x08, 0x36, 0x41, 0x00},  // {
    {0x00, 0x00, 0x7F, 0x00, 0x00},  // |
    {0x00, 0x41, 0x36, 0x08, 0x00},  // }
    {0x02, 0x01, 0x02, 0x04, 0x02},  // ~
};
struct Descender {
  char c;
  uint16_t columns[5];
};
const Descender kDescenders[] = {{'g', {0x038, 0x144, 0x144, 0x144, 0x0FC}},
                                 {'j', {0x080, 0x100, 0x104, 0x0FD, 0x000}},
                                 {'p', {0x1FC, 0x044, 0x044, 0x044, 0x038}},
                                 {'q', {0x038, 0x044, 0x044, 0x044, 0x1FC}},
                                 {'y', {0x03C, 0x140, 0x140, 0x140, 0x0FC}}};
constexpr int kGlyphAdvance = 6;  // 5 columns and one blank
constexpr int kGlyphHeight = 7;   // above the baseline; descenders take two rows more
constexpr int kGlyphRows = 9;

// Column `col` of the glyph of `code` (printable ASCII), bit 0 the top row.
uint16_t GlyphColumn(int code, int col) {
  for (const Descender& d : kDescenders) {
    if (d.c == code) return d.columns[col];
  }
  return kFont[code - 32][col];
}

int TextWidth(const std::string& s, int scale) {
  return s.empty() ? 0 : scale * (kGlyphAdvance * static_cast<int>(s.size()) - 1);
}

// ---------------------------------------------------------------------------------------------
// An RGB canvas of display values with a clip rectangle. Pixel (i, j) covers [i, i+1) x [j, j+1),
// its centre is (i + 0.5, j + 0.5).
class Canvas {
 public:
  Canvas(int width, int height, const Rgb& background)
      : width_(width), height_(height), pixels_(size_t(width) * height, background) {
    ResetClip();
  }

  void SetClip(const PixelRect& r) {
    clip_ = {std::max(0, r.x0), std::max(0, r.y0), std::min(width_, r.x1), std::min(height_, r.y1)};
  }
  void ResetClip() { clip_ = {0, 0, width_, height_}; }

  void Blend(int x, int y, const Rgb& c, double alpha) {
    if (!clip_.Contains(x, y) || !(alpha > 0)) return;
    Rgb& p = pixels_[size_t(y) * width_ + x];
    p = alpha >= 1 ? c : (1 - alpha) * p + alpha * c;
  }

  void FillRect(const PixelRect& r, const Rgb& c) {
    for (int y = r.y0; y < r.y1; ++y) {
      for (int x = r.x0; x < r.x1; ++x) Blend(x, y, c, 1.0);
    }
  }

  // One-pixel outline just inside r.
  void Frame(const PixelRect& r, const Rgb& c) {
    FillRect({r.x0, r.y0, r.x1, r.y0 + 1}, c);
    FillRect({r.x0, r.y1 - 1, r.x1, r.y1}, c);
    FillRect({r.x0, r.y0, r.x0 + 1, r.y1}, c);
    FillRect({r.x1 - 1, r.y0, r.x1, r.y1}, c);
  }

  // A segment of the given width with round caps, anti-aliased by the distance of each pixel
  // centre to the segment (coverage 1 within width/2 - 1/2, so its core has the exact colour).
  // With dash_on > 0 the stroke is on along arc lengths s (measured from *dash_phase at a, which
  // advances by the segment's length) where s mod (dash_on + dash_off) < dash_on.
  void Segment(double ax, double ay, double bx, double by, double width, const Rgb& c,
               double dash_on = 0, double dash_off = 0, double* dash_phase = nullptr) {
    const double dx = bx - ax, dy = by - ay;
    const double len2 = dx * dx + dy * dy;
    const double len = std::sqrt(len2);
    const double r = 0.5 * width + 0.5;
    const int x0 = static_cast<int>(std::floor(std::min(ax, bx) - r));
    const int x1 = static_cast<int>(std::ceil(std::max(ax, bx) + r));
    const int y0 = static_cast<int>(std::floor(std::min(ay, by) - r));
    const int y1 = static_cast<int>(std::ceil(std::max(ay, by) + r));
    const double phase = dash_phase != nullptr ? *dash_phase : 0.0;
    for (int y = std::max(y0, clip_.y0); y <= std::min(y1, clip_.y1 - 1); ++y) {
      for (int x = std::max(x0, clip_.x0); x <= std::min(x1, clip_.x1 - 1); ++x) {
        const double px = x + 0.5 - ax, py = y + 0.5 - ay;
        const double t = len2 > 0 ? std::clamp((px * dx + py * dy) / len2, 0.0, 1.0) : 0.0;
        const double ex = px - t * dx, ey = py - t * dy;
        const double coverage = std::clamp(r - std::sqrt(ex * ex + ey * ey), 0.0, 1.0);
        if (coverage <= 0) continue;
        if (dash_on > 0) {
          const double s = std::fmod(phase + t * len, dash_on + dash_off);
          if (s >= dash_on) continue;
        }
        Blend(x, y, c, coverage);
      }
    }
    if (dash_phase != nullptr) *dash_phase = std::fmod(phase + len, dash_on + dash_off);
  }

  void Dot(double cx, double cy, double radius, const Rgb& c) {
    Segment(cx, cy, cx, cy, 2 * radius, c);
  }

  // Text with its top-left corner at (x, y), each font pixel `scale` x `scale`.
  void Text(int x, int y, const std::string& s, int scale, const Rgb& c) {
    for (size_t i = 0; i < s.size(); ++i) {
      int code = static_cast<unsigned char>(s[i]);
      if (code < 32 || code > 126) code = '?';
      const int gx = x + static_cast<int>(i) * kGlyphAdvance * scale;
      for (int col = 0; col < 5; ++col) {
        const uint16_t bits = GlyphColumn(code, col);
        for (int row = 0; row < kGlyphRows; ++row) {
          if ((bits >> row) & 1) {
            FillRect(
                {gx + col * scale, y + row * scale, gx + (col + 1) * scale, y + (row + 1) * scale},
                c);
          }
        }
      }
    }
  }

  Image ToImage() const {
    Image img(width_, height_, 3);
    for (size_t i = 0; i < pixels_.size(); ++i) {
      for (int c = 0; c < 3; ++c) img.pixels[3 * i + c] = static_cast<float>(pixels_[i][c]);
    }
    return img;
  }

 private:
  int width_, height_;
  std::vector<Rgb> pixels_;
  PixelRect clip_;
};

// ---------------------------------------------------------------------------------------------
// Geometry and axes.

constexpr int kWidth = 1200;
constexpr int kHeight = 450;
constexpr int kPanelWidth = kWidth / 2;
constexpr int kMarginLeft = 84, kMarginRight = 20, kMarginTop = 40, kMarginBottom = 62;
constexpr int kTextScale = 2;
constexpr int kTextHeight = kGlyphHeight * kTextScale;
constexpr double kLineWidth = 2.0;
constexpr double kDashOn = 9.0, kDashOff = 6.0;
constexpr int kSpill = 4;
constexpr int kLegendSample = 34;  // length of the line sample in the legend
constexpr int kLegendRow = 22;
constexpr int kLegendPad = 8;

const Rgb kBackground = Rgb::Constant(1.0);
const Rgb kInk = Rgb::Constant(0.15);
const Rgb kGrid = Rgb::Constant(0.9);
const Rgb kMinorGrid = Rgb::Constant(0.96);
const Rgb kFrameColor = Rgb::Constant(0.35);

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

  const std::vector<std::string> entries = LegendEntries(series);
  int text_width = 0;
  for (const std::string& e : entries) text_width = std::max(text_width, TextWidth(e, kTextScale));
  const PixelRect& area = layout.iteration_plot;
  const int w = std::min(area.x1 - area.x0 - 2 * kLegendPad,
                         2 * kLegendPad + kLegendSample + kLegendPad + text_width);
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
  Canvas canvas(layout.width, layout.height, kBackground);
  const Axis loss_axis = LossAxis(series);

  for (int panel = 0; panel < 2; ++panel) {
    const bool seconds = panel == 1;
    const Mapping map{panel == 0 ? layout.iteration_plot : layout.seconds_plot,
                      XAxis(series, seconds), loss_axis};
    const PixelRect& area = map.area;

    // Grid: every decade, and 2..9 times it when there are few decades.
    const int decades = static_cast<int>(std::lround(loss_axis.hi - loss_axis.lo));
    const int label_every = std::max(1, (decades + 7) / 8);
    canvas.SetClip(area);
    if (decades <= 4) {
      for (int d = static_cast<int>(loss_axis.lo); d < static_cast<int>(loss_axis.hi); ++d) {
        for (int k = 2; k <= 9; ++k) {
          const int y = static_cast<int>(std::floor(map.Y(k * std::pow(10.0, d))));
          canvas.FillRect({area.x0, y, area.x1, y + 1}, kMinorGrid);
        }
      }
    }
    for (int d = static_cast<int>(loss_axis.lo); d <= static_cast<int>(loss_axis.hi); ++d) {
      const int y = std::min(area.y1 - 1, static_cast<int>(std::floor(map.Y(std::pow(10.0, d)))));
      canvas.FillRect({area.x0, y, area.x1, y + 1}, kGrid);
    }
    // Iterations are whole numbers: no ticks between them.
    const double step = std::max(seconds ? 0.0 : 1.0, NiceStep(map.x.hi - map.x.lo, 6));
    std::vector<double> xticks;
    for (double v = std::ceil(map.x.lo / step) * step; v <= map.x.hi + 1e-9 * step; v += step) {
      xticks.push_back(v);
    }
    for (double v : xticks) {
      const int x = static_cast<int>(std::floor(map.X(v)));
      canvas.FillRect({x, area.y0, x + 1, area.y1}, kGrid);
    }

    // Curves: held-out first, so that the solid train line stays on top. They may spill a few
    // pixels past the frame, so that a point on the decade at the edge is seen whole.
    canvas.SetClip({area.x0 - kSpill, area.y0 - kSpill, area.x1 + kSpill, area.y1 + kSpill});
    for (size_t si = 0; si < series.size(); ++si) {
      const ConvergenceSeries& s = series[si];
      const Rgb color = ConvergenceSeriesColor(static_cast<int>(si));
      const std::vector<double>& x = seconds ? s.seconds : s.iteration;
      if (!s.holdout_loss.empty()) {
        const auto points = CurvePoints(map, x, s.holdout_loss);
        double phase = 0;
        for (size_t i = 0; i + 1 < points.size(); ++i) {
          canvas.Segment(points[i].first, points[i].second, points[i + 1].first,
                         points[i + 1].second, kLineWidth, color, kDashOn, kDashOff, &phase);
        }
        // Held-out losses are sparse: mark where they were evaluated.
        if (points.size() <= 60) {
          for (const auto& p : points) canvas.Dot(p.first, p.second, 2.5, color);
        }
      }
    }
    for (size_t si = 0; si < series.size(); ++si) {
      const ConvergenceSeries& s = series[si];
      const Rgb color = ConvergenceSeriesColor(static_cast<int>(si));
      const auto points = CurvePoints(map, seconds ? s.seconds : s.iteration, s.train_loss);
      if (points.size() == 1) canvas.Dot(points[0].first, points[0].second, 3.0, color);
      for (size_t i = 0; i + 1 < points.size(); ++i) {
        canvas.Segment(points[i].first, points[i].second, points[i + 1].first, points[i + 1].second,
                       kLineWidth, color);
      }
    }
    canvas.ResetClip();

    // Frame, ticks and labels.
    canvas.Frame({area.x0 - 1, area.y0 - 1, area.x1 + 1, area.y1 + 1}, kFrameColor);
    for (int d = static_cast<int>(loss_axis.lo); d <= static_cast<int>(loss_axis.hi); ++d) {
      const int y = std::min(area.y1 - 1, static_cast<int>(std::floor(map.Y(std::pow(10.0, d)))));
      canvas.FillRect({area.x0 - 7, y, area.x0 - 1, y + 1}, kInk);
      if ((d - static_cast<int>(loss_axis.lo)) % label_every != 0) continue;
      const std::string label = FormatDecade(d);
      canvas.Text(area.x0 - 11 - TextWidth(label, kTextScale), y - kTextHeight / 2, label,
                  kTextScale, kInk);
    }
    if (decades <= 4) {
      for (int d = static_cast<int>(loss_axis.lo); d < static_cast<int>(loss_axis.hi); ++d) {
        for (int k = 2; k <= 9; ++k) {
          const int y = static_cast<int>(std::floor(map.Y(k * std::pow(10.0, d))));
          canvas.FillRect({area.x0 - 4, y, area.x0 - 1, y + 1}, kInk);
        }
      }
    }
    for (double v : xticks) {
      const int x = static_cast<int>(std::floor(map.X(v)));
      canvas.FillRect({x, area.y1 + 1, x + 1, area.y1 + 7}, kInk);
      const std::string label = FormatTick(v, step);
      canvas.Text(x - TextWidth(label, kTextScale) / 2, area.y1 + 11, label, kTextScale, kInk);
    }
    const std::string xlabel = seconds ? "wall time (s)" : "iteration";
    canvas.Text((area.x0 + area.x1 - TextWidth(xlabel, kTextScale)) / 2,
                area.y1 + 11 + kTextHeight + 10, xlabel, kTextScale, kInk);
    const std::string title = seconds ? "loss vs wall time" : "loss vs iteration";
    canvas.Text((area.x0 + area.x1 - TextWidth(title, kTextScale)) / 2, 12, title, kTextScale,
                kInk);
  }

  // Legend.
  const std::vector<std::string> entries = LegendEntries(series);
  if (!entries.empty()) {
    const PixelRect& r = layout.legend;
    canvas.FillRect(r, kBackground);
    canvas.Frame(r, kFrameColor);
    canvas.SetClip({r.x0 + 1, r.y0 + 1, r.x1 - 1, r.y1 - 1});
    int row = 0;
    for (size_t si = 0; si < series.size(); ++si) {
      const Rgb color = ConvergenceSeriesColor(static_cast<int>(si));
      for (int holdout = 0; holdout < (HasHoldout(series[si]) ? 2 : 1); ++holdout) {
        const int y = r.y0 + kLegendPad + row * kLegendRow;
        const double line_y = y + kTextHeight / 2.0;
        const double x0 = r.x0 + kLegendPad, x1 = x0 + kLegendSample;
        if (holdout) {
          double phase = 0;
          canvas.Segment(x0, line_y, x1, line_y, kLineWidth, color, kDashOn, kDashOff, &phase);
        } else {
          canvas.Segment(x0, line_y, x1, line_y, kLineWidth, color);
        }
        canvas.Text(static_cast<int>(x1) + kLegendPad, y, entries[row], kTextScale, kInk);
        ++row;
      }
    }
    canvas.ResetClip();
  }
  *picture = canvas.ToImage();
  return true;
}

bool WriteConvergencePlot(const std::string& path, const std::vector<ConvergenceSeries>& series,
                          std::string* error) {
  Image picture;
  if (!RenderConvergencePlot(series, &picture, error)) {
    *error = "cannot write " + path + ": " + *error;
    return false;
  }
  // The canvas holds display values: written as they are, not sRGB-encoded again.
  return WriteMaskPng(path, picture, error);
}

}  // namespace ivory
