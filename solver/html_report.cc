#include "solver/html_report.h"

#include <glog/logging.h>

#include <cmath>
#include <cstdio>
#include <map>

#include "data/file_util.h"
#include "solver/fit_report.h"

namespace ivory {
namespace {

const char kNotAvailable[] = "\xe2\x80\x94";  // an em dash: no value
const char kArrow[] = " \xe2\x86\x92 ";       // first → last

std::string Format(const char* format, double v) {
  if (std::isnan(v)) return kNotAvailable;
  char buf[48];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}
std::string Value(double v) { return Format("%.6g", v); }
std::string Loss(double v) { return Format("%.4e", v); }

// One argument as a POSIX shell word, so that the command line can be pasted back.
std::string ShellWord(const std::string& arg) {
  bool plain = !arg.empty();
  for (char c : arg) {
    const bool safe = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      std::string("_-./=:,+@%").find(c) != std::string::npos;
    plain = plain && safe;
  }
  if (plain) return arg;
  std::string out = "'";
  for (char c : arg) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string Cell(const std::string& text, const char* cls = nullptr) {
  std::string out = cls == nullptr ? "<td>" : std::string("<td class=\"") + cls + "\">";
  return out + HtmlEscape(text) + "</td>";
}

std::string RunRow(const std::string& id, const std::string& label, const std::string& value) {
  return "<tr><th>" + HtmlEscape(label) + "</th><td id=\"" + id + "\">" + HtmlEscape(value) +
         "</td></tr>\n";
}

const char kStyle[] = R"(<style>
body { font-family: sans-serif; margin: 1.5em; color: #222; }
table { border-collapse: collapse; }
th, td { padding: 0.15em 0.6em; text-align: left; vertical-align: top; }
table.params td.number, table.groups td.number { text-align: right; font-family: monospace; }
table.params tr:nth-child(even), table.groups tr:nth-child(even) { background: #f3f3f3; }
code { white-space: pre-wrap; word-break: break-all; }
figure.photo { display: inline-block; margin: 0 1em 1em 0; }
figure.held-out figcaption .role { color: #a33; font-weight: bold; }
img { max-width: 100%; }
p.broken { color: #c00; font-weight: bold; }
</style>
)";

// Marks the images that did not decode, visibly, and records the count for tests.
const char kImageCheckScript[] = R"(<script>
window.addEventListener('load', function () {
  var images = document.images, decoded = 0;
  for (var i = 0; i < images.length; ++i) {
    var img = images[i];
    img.setAttribute('data-natural-width', img.naturalWidth);
    if (img.naturalWidth > 0) { ++decoded; continue; }
    var at = img.parentNode.tagName === 'PICTURE' ? img.parentNode : img;
    var note = document.createElement('p');
    note.className = 'broken';
    note.textContent = 'could not load ' + (img.currentSrc || img.getAttribute('src'));
    at.parentNode.insertBefore(note, at.nextSibling);
  }
  document.body.setAttribute('data-images-decoded', decoded + '/' + images.length);
});
</script>
)";

std::string RunSection(const HtmlReportInputs& in) {
  std::string command;
  for (const std::string& arg : in.command_line) {
    command += (command.empty() ? "" : " ") + ShellWord(arg);
  }
  int fitted = 0, held = 0;
  for (const ReportPhoto& p : in.photos) ++(p.held_out ? held : fitted);
  const std::string per_iteration =
      in.iterations > 0 ? Format("%.3g", in.seconds / in.iterations) : kNotAvailable;
  std::string out = "<section id=\"run\">\n<h2>Run</h2>\n<table class=\"run\">\n";
  out += RunRow("scene", "scene", in.scene_path);
  out += "<tr><th>command line</th><td><code id=\"command-line\">" + HtmlEscape(command) +
         "</code></td></tr>\n";
  out += RunRow("start-time", "started", in.start_time);
  out += RunRow("optimizer", "optimizer", in.optimizer);
  out += RunRow("iterations", "iterations", std::to_string(in.iterations));
  out += RunRow(
      "seconds", "time",
      Format("%.3g", in.seconds) + " s in all, " + per_iteration + " s per iteration (mean)");
  out += RunRow("train-loss", "training loss",
                Loss(in.train_loss_first) + kArrow + Loss(in.train_loss_last));
  if (held > 0) {
    out += RunRow("holdout-loss", "held-out loss",
                  Loss(in.holdout_loss_first) + kArrow + Loss(in.holdout_loss_last));
  }
  out += RunRow("photo-counts", "photos",
                std::to_string(fitted) + " fitted, " + std::to_string(held) + " held out");
  out += RunRow("safeguards", "safeguards", in.safeguards);
  return out + "</table>\n</section>\n";
}

std::string ConvergenceSection(const HtmlReportInputs& in) {
  std::string out = "<section id=\"convergence\">\n<h2>Convergence</h2>\n";
  if (in.convergence_png.empty() && in.convergence_svg.empty()) {
    return out + "<p>No convergence plot was written.</p>\n</section>\n";
  }
  const std::string png = HtmlEscape(UrlPathEscape(in.convergence_png));
  const std::string svg = HtmlEscape(UrlPathEscape(in.convergence_svg));
  const char alt[] = " alt=\"loss against iteration\"";
  if (in.convergence_svg.empty()) {
    out += "<p><img class=\"convergence\" src=\"" + png + "\"" + alt + "></p>\n";
  } else if (in.convergence_png.empty()) {
    out += "<p><img class=\"convergence\" src=\"" + svg + "\"" + alt + "></p>\n";
  } else {
    out += "<p><picture><source srcset=\"" + svg +
           "\" type=\"image/svg+xml\"><img class=\"convergence\" src=\"" + png + "\"" + alt +
           "></picture></p>\n";
  }
  out += "<p>Files:";
  if (!in.convergence_svg.empty()) out += " <a href=\"" + svg + "\">SVG</a>";
  if (!in.convergence_png.empty()) out += " <a href=\"" + png + "\">PNG</a>";
  return out + "</p>\n</section>\n";
}

std::string PhotoSection(const HtmlReportInputs& in) {
  std::string out = "<section id=\"photos\">\n<h2>Photos</h2>\n";
  if (in.compare_spp > 0) {
    out +=
        "<p>Each: photo | fit | difference. Loss: mean squared error per valid "
        "pixel-channel of the fit rendered at " +
        std::to_string(in.compare_spp) +
        " samples per pixel (its Monte Carlo noise included).</p>\n";
  }
  for (const ReportPhoto& p : in.photos) {
    const char* role = p.held_out ? "held-out" : "fitted";
    out += std::string("<figure class=\"photo ") + role + "\" data-role=\"" + role +
           "\" data-camera=\"" + HtmlEscape(p.camera) + "\" data-light=\"" + HtmlEscape(p.light) +
           "\">\n<figcaption>" + HtmlEscape(p.camera + " / " + p.light) +
           " \xe2\x80\x94 <span class=\"role\">" + (p.held_out ? "held out" : "fitted") + "</span>";
    if (!std::isnan(p.loss)) out += ", loss <span class=\"loss\">" + Loss(p.loss) + "</span>";
    out += "</figcaption>\n";
    if (p.image.empty()) {
      out += "<p>No comparison image (--compare=false).</p>\n";
    } else {
      out += "<img src=\"" + HtmlEscape(UrlPathEscape(p.image)) + "\" alt=\"" +
             HtmlEscape(p.camera + " " + p.light + ": photo, fit, difference") + "\">\n";
    }
    out += "</figure>\n";
  }
  return out + "</section>\n";
}

bool IsFree(const HtmlReportInputs& in, int i) { return in.free.empty() || in.free[i]; }

std::string GroupTable(const HtmlReportInputs& in) {
  const ParameterLayout& layout = *in.layout;
  const std::map<std::string, double> median =
      MedianRelativeErrorByGroup(layout, in.final_values, in.truth, in.free);
  std::map<std::string, int> count;
  for (int i = 0; i < layout.size(); ++i) {
    if (IsFree(in, i)) ++count[ParameterGroup(layout.name(i))];
  }
  std::string out =
      "<h3>Per group</h3>\n<table class=\"groups\">\n<thead><tr><th>group</th><th>free "
      "scalars</th><th>median error</th></tr></thead>\n<tbody>\n";
  for (const auto& [group, error] : median) {
    out += "<tr class=\"group\" data-group=\"" + HtmlEscape(group) + "\">" + Cell(group) +
           Cell(std::to_string(count[group]), "number") + Cell(Value(error), "number") + "</tr>\n";
  }
  return out + "</tbody>\n</table>\n";
}

std::string ParameterSection(const HtmlReportInputs& in) {
  const ParameterLayout& layout = *in.layout;
  const bool truth = !in.truth.empty();
  const bool se = !in.standard_error.empty();
  int num_free = 0;
  for (int i = 0; i < layout.size(); ++i) num_free += IsFree(in, i);
  std::string out = "<section id=\"parameters\">\n<h2>Parameters</h2>\n<p>" +
                    std::to_string(num_free) + " of " + std::to_string(layout.size()) +
                    " scalars free (physical values).";
  if (truth) {
    out +=
        " Error = |final \xe2\x88\x92 true| / |true|, except dentin_weights: |final "
        "\xe2\x88\x92 true| (the true weight can be 0).";
  }
  out +=
      "</p>\n<table class=\"params\">\n<thead><tr><th>parameter</th><th>initial</th>"
      "<th>final</th><th>standard error</th>";
  if (truth) out += "<th>true</th><th>error</th>";
  if (truth && se) out += "<th>|final \xe2\x88\x92 true| / SE</th>";
  out += "</tr></thead>\n<tbody>\n";
  for (int i = 0; i < layout.size(); ++i) {
    if (!IsFree(in, i)) continue;
    const std::string& name = layout.name(i);
    const double sigma = se ? in.standard_error[i] : std::nan("");
    out += "<tr class=\"param\" data-name=\"" + HtmlEscape(name) + "\" data-group=\"" +
           HtmlEscape(ParameterGroup(name)) + "\">" + Cell(name) +
           Cell(Value(in.initial[i]), "number") + Cell(Value(in.final_values[i]), "number") +
           Cell(Value(sigma), "number se");
    if (truth) {
      out += Cell(Value(in.truth[i]), "number") +
             Cell(Value(ParameterError(layout.kind(i), in.final_values[i], in.truth[i])), "number");
    }
    if (truth && se) {
      out += Cell(Value(std::abs(in.final_values[i] - in.truth[i]) / sigma), "number");
    }
    out += "</tr>\n";
  }
  out += "</tbody>\n</table>\n";
  if (!in.standard_error_note.empty()) {
    out += "<p class=\"note\" id=\"standard-error-note\">Standard errors: " +
           HtmlEscape(in.standard_error_note) + "</p>\n";
  }
  if (truth) out += GroupTable(in);
  return out + "</section>\n";
}

}  // namespace

void SetTimingsFromRows(const std::vector<ConvergenceRow>& rows, HtmlReportInputs* inputs) {
  if (rows.empty()) return;
  inputs->iterations = rows.back().iteration;
  inputs->seconds = rows.back().seconds;
  inputs->train_loss_first = rows.front().train_loss;
  inputs->train_loss_last = rows.back().train_loss;
  inputs->holdout_loss_first = rows.front().holdout_loss;
  inputs->holdout_loss_last = rows.back().holdout_loss;
}

std::string HtmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string UrlPathEscape(const std::string& path) {
  static const char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : path) {
    const bool keep = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '-' || c == '.' || c == '_' || c == '~' || c == '/';
    if (keep) {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}

std::string BuildHtmlReport(const HtmlReportInputs& in) {
  CHECK(in.layout != nullptr) << "HtmlReportInputs::layout is required";
  const size_t n = in.layout->size();
  CHECK_EQ(in.initial.size(), n);
  CHECK_EQ(in.final_values.size(), n);
  CHECK(in.truth.empty() || in.truth.size() == n) << in.truth.size() << " true values, " << n;
  CHECK(in.free.empty() || in.free.size() == n) << in.free.size() << " free flags, " << n;
  CHECK(in.standard_error.empty() || in.standard_error.size() == n)
      << in.standard_error.size() << " standard errors, " << n;
  std::string out =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>ivory fit: " +
      HtmlEscape(in.scene_path) + "</title>\n" + kStyle +
      "</head>\n<body>\n<h1>ivory fit report</h1>\n";
  out += RunSection(in) + ConvergenceSection(in) + PhotoSection(in) + ParameterSection(in);
  return out + kImageCheckScript + "</body>\n</html>\n";
}

bool WriteHtmlReport(const std::string& path, const HtmlReportInputs& inputs, std::string* error) {
  return WriteFileAtomic(path, BuildHtmlReport(inputs), error);
}

}  // namespace ivory
