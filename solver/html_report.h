// OUT/report.html of a solve: what a person reads after a fit, in one page that opens from the
// output folder. It shows the run (command line, start time, timings, losses, safeguards), every
// photo's comparison image (photo | fit | difference) marked fitted or held out, the
// convergence plot, and one table row per free scalar (initial, final, standard error, truth
// and error where known), with the per-group median error of solver/fit_report.h.
//
// Images are referenced by paths relative to the report's folder (percent-encoded), so the
// folder can be moved or copied as a whole. Every string from the run is HTML-escaped. A small
// inline script marks, once the page has loaded, each image that did not decode (a visible note
// for the reader) and writes each image's naturalWidth into data-natural-width and the count
// of decoded images into <body data-images-decoded="K/N"> (what tests/report_browser_test.sh
// checks in a real browser).
#ifndef IVORY_SOLVER_HTML_REPORT_H_
#define IVORY_SOLVER_HTML_REPORT_H_

#include <limits>
#include <string>
#include <vector>

#include "model/parameter_layout.h"
#include "solver/convergence_log.h"

namespace ivory {

struct ReportPhoto {
  std::string camera, light;
  bool held_out = false;
  // The photo | fit | difference image, relative to the report's folder (e.g.
  // "compare/left_L00.png"); empty when none was written (--compare=false).
  std::string image;
  // Mean squared error per valid pixel-channel of the comparison render; NaN when not evaluated.
  double loss = std::numeric_limits<double>::quiet_NaN();
};

struct HtmlReportInputs {
  // ---- The run.
  std::vector<std::string> command_line;  // argv, the program first
  std::string start_time;                 // as printed, e.g. "2026-12-16 20:30:05 UTC"
  std::string scene_path;
  std::string optimizer;
  std::string safeguards;  // SafeguardCounts::ToString()
  // From the session's convergence rows (SetTimingsFromRows).
  int iterations = 0;
  double seconds = 0;
  double train_loss_first = std::numeric_limits<double>::quiet_NaN();
  double train_loss_last = std::numeric_limits<double>::quiet_NaN();
  double holdout_loss_first = std::numeric_limits<double>::quiet_NaN();
  double holdout_loss_last = std::numeric_limits<double>::quiet_NaN();

  // ---- Pictures, relative to the report's folder. With an SVG the page shows it and falls
  // back to the PNG in browsers that do not render SVG; empty strings: no plot.
  std::string convergence_png;
  std::string convergence_svg;
  std::vector<ReportPhoto> photos;
  int compare_spp = 0;  // samples per pixel of the comparison renders (0: none made)

  // ---- Parameters: every vector has layout->size() entries, or is empty where it says so.
  const ParameterLayout* layout = nullptr;  // not owned; required
  std::vector<double> initial, final_values;
  std::vector<double> truth;           // empty: no truth known (no truth columns)
  std::vector<bool> free;              // empty: every scalar free
  std::vector<double> standard_error;  // empty: not computed; NaN entries: not computed for it
  // Shown under the table: how the standard errors were computed, or why there are none.
  std::string standard_error_note;
};

// Copies the iteration count, the seconds and the first and last losses of `rows` (the session's
// log, a resumed run's earlier rows included) into `inputs`. No rows: leaves them as they are.
void SetTimingsFromRows(const std::vector<ConvergenceRow>& rows, HtmlReportInputs* inputs);

// `text` with & < > " ' replaced by character references.
std::string HtmlEscape(const std::string& text);

// A relative path as a URL path: every byte but A-Z a-z 0-9 - . _ ~ / percent-encoded (a camera
// named "a#b" must not end the URL at the '#').
std::string UrlPathEscape(const std::string& path);

// The page. CHECKs that `layout` is set and the vectors have the sizes above.
std::string BuildHtmlReport(const HtmlReportInputs& inputs);

// BuildHtmlReport written atomically (data/file_util.h) to `path`.
bool WriteHtmlReport(const std::string& path, const HtmlReportInputs& inputs, std::string* error);

}  // namespace ivory

#endif  // IVORY_SOLVER_HTML_REPORT_H_
