#include "prepare/photo_radiometry.h"

#include <OpenImageIO/imageio.h>

#include <Eigen/QR>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "data/file_util.h"

namespace ivory {
namespace {

std::string Lower(std::string s) {
  for (char& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, ',')) fields.push_back(Trim(f));
  if (!line.empty() && line.back() == ',') fields.push_back("");
  return fields;
}

bool ParseDouble(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(*v);
}

std::string SizeText(const Image& image) {
  return std::to_string(image.width) + "x" + std::to_string(image.height);
}

// Index of a colour channel of `photo` for output channel c (RGB; grey repeated).
int SourceChannel(const Image& codes, int c) { return codes.channels >= 3 ? c : 0; }

}  // namespace

bool TransferOfColorSpace(const std::string& color_space, bool is_float, Transfer* transfer,
                          std::string* error) {
  const std::string cs = Lower(color_space);
  Transfer t;
  t.name = color_space;
  if (cs.empty()) {
    t.kind = is_float ? Transfer::kLinear : Transfer::kSrgb;
    t.name = is_float ? "linear (float format, untagged)" : "sRGB (integer format, untagged)";
  } else if (cs == "srgb" || cs == "srgb_texture" || cs == "srgb_tx") {
    t.kind = Transfer::kSrgb;
  } else if (cs == "linear" || cs == "scene_linear" || cs == "lin_srgb" || cs == "lin_rec709" ||
             cs == "raw" || cs == "srgb-linear") {
    t.kind = Transfer::kLinear;
  } else if (cs.rfind("gamma", 0) == 0 && ParseDouble(cs.substr(5), &t.gamma) && t.gamma > 0) {
    t.kind = Transfer::kGamma;
  } else {
    *error = "oiio:ColorSpace \"" + color_space +
             "\" is not a colour space ivory_prepare decodes (sRGB, linear, GammaX.Y): convert "
             "the photo to one of those";
    return false;
  }
  *transfer = t;
  return true;
}

bool ReadPhotoCodes(const std::string& path, PhotoCodes* photo, std::string* error,
                    const std::string& color_space) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    *error = path + ": no such file";
    return false;
  }
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);  // PNG alpha: colour not premultiplied on read
  // Camera raw: LibRaw's demosaic with a linear transfer and sRGB/Rec.709 primaries, so that the
  // codes are proportional to the sensor's signal (OIIO's default is the sRGB curve, like JPEG).
  config.attribute("raw:ColorSpace", "linear");
  auto in = OIIO::ImageInput::open(path, &config);
  if (!in) {
    std::string global = OIIO::geterror();
    *error = path + ": cannot read image: " + (global.empty() ? "unknown format" : global);
    return false;
  }
  const OIIO::ImageSpec spec = in->spec();
  // A raw file LibRaw refused (an unknown camera, a DNG under 22 pixels a side) can still open
  // as a TIFF: its undecoded colour-filter mosaic, one channel, would read as a grey photo.
  if (spec.get_int_attribute("tiff:PhotometricInterpretation") == 32803) {
    *error = path +
             ": a raw colour-filter-array mosaic that LibRaw (OIIO's raw plugin) did not decode; "
             "convert it to a linear 16-bit TIFF with a raw converter";
    return false;
  }
  if (spec.deep || spec.depth > 1 || spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) {
    *error = path + ": not a 2D image (deep, volume or empty)";
    return false;
  }
  PhotoCodes p;
  p.format = in->format_name();
  p.bits = static_cast<int>(spec.format.size() * 8);
  const auto base = spec.format.basetype;
  p.is_float = base == OIIO::TypeDesc::FLOAT || base == OIIO::TypeDesc::HALF ||
               base == OIIO::TypeDesc::DOUBLE;
  const std::string tagged =
      color_space.empty() ? std::string(spec.get_string_attribute("oiio:ColorSpace")) : color_space;
  if (!TransferOfColorSpace(tagged, p.is_float, &p.transfer, error)) {
    *error = path + ": " + *error;
    return false;
  }
  p.codes = Image(spec.width, spec.height, spec.nchannels);
  // Integer codes arrive scaled to [0, 1] of full scale (code / (2^bits - 1)).
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, p.codes.pixels.data())) {
    *error = path + ": cannot read image: " + in->geterror();
    return false;
  }
  in->close();
  *photo = std::move(p);
  return true;
}

Image LinearRgb(const PhotoCodes& photo) {
  const Image& codes = photo.codes;
  Image rgb(codes.width, codes.height, 3);
  for (int y = 0; y < codes.height; ++y) {
    for (int x = 0; x < codes.width; ++x) {
      for (int c = 0; c < 3; ++c) {
        const float v = codes.at(x, y, SourceChannel(codes, c));
        float linear = v;
        switch (photo.transfer.kind) {
          case Transfer::kSrgb:
            linear = SrgbToLinear(v);  // data/image.h: the exact IEC 61966-2-1 curve
            break;
          case Transfer::kGamma:
            linear = v > 0 ? static_cast<float>(std::pow(double(v), photo.transfer.gamma)) : v;
            break;
          case Transfer::kLinear:
            break;
        }
        rgb.at(x, y, c) = linear;
      }
    }
  }
  return rgb;
}

Image UnsaturatedMask(const PhotoCodes& photo, double saturation) {
  const Image& codes = photo.codes;
  Image mask(codes.width, codes.height, 1);
  const int colors = codes.channels >= 3 ? 3 : 1;
  for (int y = 0; y < codes.height; ++y) {
    for (int x = 0; x < codes.width; ++x) {
      bool clipped = false;
      for (int c = 0; c < colors; ++c) clipped |= !(codes.at(x, y, c) < saturation);  // NaN too
      mask.at(x, y, 0) = clipped ? 0.f : 1.f;
    }
  }
  return mask;
}

bool SubtractBlackFrame(const Image& black, const std::string& black_path,
                        const std::string& photo_path, Image* image, std::string* error) {
  if (black.width != image->width || black.height != image->height ||
      black.channels != image->channels) {
    *error = black_path + ": the black frame is " + SizeText(black) + " but " + photo_path +
             " is " + SizeText(*image) + ": a black frame must be taken at the photos' size";
    return false;
  }
  for (size_t i = 0; i < image->pixels.size(); ++i) image->pixels[i] -= black.pixels[i];
  return true;
}

bool ReadColorChart(const std::string& path, ColorChart* chart, std::string* error) {
  std::string text;
  if (!ReadFile(path, &text, error)) return false;
  ColorChart out;
  std::stringstream ss(text);
  std::string line;
  int line_number = 0;
  bool first_content = true;
  static const char* kFields[] = {"measured_r",  "measured_g",  "measured_b",
                                  "reference_r", "reference_g", "reference_b"};
  while (std::getline(ss, line)) {
    ++line_number;
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    std::vector<std::string> f = SplitCsv(trimmed);
    const bool is_first = first_content;
    first_content = false;
    double probe;
    const bool named = f.size() == 7;
    if (is_first && !(f.size() >= 6 && ParseDouble(f[named ? 1 : 0], &probe))) continue;  // header
    if (f.size() != 6 && f.size() != 7) {
      *error = path + ": line " + std::to_string(line_number) + ": " + std::to_string(f.size()) +
               " fields; expected name,measured_r,measured_g,measured_b,reference_r,reference_g,"
               "reference_b (the name optional)";
      return false;
    }
    double v[6];
    for (int k = 0; k < 6; ++k) {
      const std::string& field = f[k + (named ? 1 : 0)];
      if (!ParseDouble(field, &v[k])) {
        *error = path + ": line " + std::to_string(line_number) + ": " + kFields[k] + " = \"" +
                 field + "\" is not a number";
        return false;
      }
    }
    out.names.push_back(named ? f[0] : "patch" + std::to_string(out.names.size() + 1));
    out.measured.emplace_back(v[0], v[1], v[2]);
    out.reference.emplace_back(v[3], v[4], v[5]);
  }
  *chart = std::move(out);
  return true;
}

bool FitColorMatrix(const ColorChart& chart, const std::string& source, Eigen::Matrix3d* matrix,
                    double* rms_residual, std::string* error) {
  const int n = static_cast<int>(chart.measured.size());
  // Nine unknowns, three equations a patch: three patches determine M exactly and leave no
  // redundancy to average noise or reveal a wrong patch; four is the least that over-determines.
  if (n < 4) {
    *error = source + ": " + std::to_string(n) +
             " colour-chart patch(es); a 3x3 colour matrix needs at least 4";
    return false;
  }
  Eigen::MatrixXd a(n, 3), b(n, 3);
  for (int i = 0; i < n; ++i) {
    a.row(i) = chart.measured[i].transpose();
    b.row(i) = chart.reference[i].transpose();
  }
  // Rows of A M^T = B: each output channel its own least-squares problem over the patches.
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  if (qr.rank() < 3) {
    *error = source + ": the measured patch colours span only " + std::to_string(qr.rank()) +
             " colour direction(s); the chart needs patches of different hues (rank 3)";
    return false;
  }
  const Eigen::MatrixXd mt = qr.solve(b);
  *matrix = mt.transpose();
  *rms_residual = std::sqrt((a * mt - b).squaredNorm() / (3.0 * n));
  return true;
}

void ApplyColorMatrix(const Eigen::Matrix3d& matrix, Image* rgb) {
  const Eigen::Matrix3f m = matrix.cast<float>();
  for (size_t p = 0; p < size_t(rgb->width) * rgb->height; ++p) {
    float* v = &rgb->pixels[p * 3];
    const Eigen::Vector3f out = m * Eigen::Vector3f(v[0], v[1], v[2]);
    v[0] = out[0];
    v[1] = out[1];
    v[2] = out[2];
  }
}

namespace {

std::string OutputPath(const std::string& photo, const std::string& out_dir,
                       const std::string& suffix) {
  const std::filesystem::path p(photo);
  const std::string dir = out_dir.empty() ? p.parent_path().string() : out_dir;
  const std::string name = p.stem().string() + suffix;
  return dir.empty() ? name : (std::filesystem::path(dir) / name).string();
}

bool SamePath(const std::string& a, const std::string& b) {
  return std::filesystem::absolute(a).lexically_normal() ==
         std::filesystem::absolute(b).lexically_normal();
}

}  // namespace

std::string LinearExrPathFor(const std::string& photo, const std::string& out_dir) {
  return OutputPath(photo, out_dir, "_linear.exr");
}

std::string ValidMaskPathFor(const std::string& photo, const std::string& out_dir) {
  return OutputPath(photo, out_dir, "_valid.png");
}

bool PreparePhotos(const std::vector<std::string>& photos, const PhotoPreparationOptions& options,
                   PhotoPreparationReport* report, std::string* error) {
  if (photos.empty()) {
    *error = "no photos given";
    return false;
  }
  if (!(options.saturation > 0 && options.saturation <= 1)) {
    *error = "--saturation=" + std::to_string(options.saturation) +
             ": must be in (0, 1], a fraction of the full code scale";
    return false;
  }
  PhotoPreparationReport r;
  // Every input read and checked first: a bad one writes nothing.
  Image black;
  if (!options.black_frame.empty()) {
    PhotoCodes codes;
    if (!ReadPhotoCodes(options.black_frame, &codes, error, options.color_space)) return false;
    black = LinearRgb(codes);
  }
  if (!options.color_chart.empty()) {
    ColorChart chart;
    if (!ReadColorChart(options.color_chart, &chart, error)) return false;
    if (!FitColorMatrix(chart, options.color_chart, &r.matrix, &r.chart_rms, error)) return false;
    r.has_matrix = true;
    r.chart_patches = static_cast<int>(chart.measured.size());
  }
  std::vector<std::string> outputs;
  for (const std::string& photo : photos) {
    outputs.push_back(LinearExrPathFor(photo, options.out_dir));
    outputs.push_back(ValidMaskPathFor(photo, options.out_dir));
  }
  std::vector<std::string> inputs = photos;
  if (!options.black_frame.empty()) inputs.push_back(options.black_frame);
  if (!options.color_chart.empty()) inputs.push_back(options.color_chart);
  for (size_t i = 0; i < outputs.size(); ++i) {
    for (const std::string& in : inputs) {
      if (SamePath(outputs[i], in)) {
        *error = in + ": would be overwritten by the prepared " + outputs[i] +
                 "; inputs are never replaced: give --out=DIR or rename it";
        return false;
      }
    }
    for (size_t j = 0; j < i; ++j) {
      if (SamePath(outputs[i], outputs[j])) {
        *error = outputs[i] + ": two photos (" + photos[i / 2] + ", " + photos[j / 2] +
                 ") would be prepared into the same file";
        return false;
      }
    }
  }
  std::vector<Image> linear(photos.size()), valid(photos.size());
  for (size_t i = 0; i < photos.size(); ++i) {
    PhotoCodes codes;
    if (!ReadPhotoCodes(photos[i], &codes, error, options.color_space)) return false;
    valid[i] = UnsaturatedMask(codes, options.saturation);
    linear[i] = LinearRgb(codes);
    if (!options.black_frame.empty() &&
        !SubtractBlackFrame(black, options.black_frame, photos[i], &linear[i], error)) {
      return false;
    }
    if (r.has_matrix) ApplyColorMatrix(r.matrix, &linear[i]);
    PreparedPhoto p;
    p.source = photos[i];
    p.linear_exr = outputs[2 * i];
    p.valid_png = outputs[2 * i + 1];
    p.transfer = codes.transfer;
    for (float v : valid[i].pixels) p.saturated_pixels += v == 0.f;
    r.photos.push_back(p);
  }
  if (!options.out_dir.empty() && !MakeDirectories(options.out_dir, error)) return false;
  for (size_t i = 0; i < photos.size(); ++i) {
    if (!WriteExr(r.photos[i].linear_exr, linear[i], error) ||
        !WriteMaskPng(r.photos[i].valid_png, valid[i], error)) {
      return false;
    }
  }
  *report = std::move(r);
  return true;
}

}  // namespace ivory
