#include "prepare/light_calibration.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "data/file_util.h"
#include "model/constants.h"
#include "render/pinhole_camera.h"  // header only: the renderer's own camera rays

namespace ivory {
namespace {

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

bool ParseDouble(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(*v);
}

}  // namespace

bool ReferenceGeometry::Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double* t,
                                  Eigen::Vector3d* n) const {
  if (kind == kSphere) {
    const Eigen::Vector3d oc = o - center;
    const double b = oc.dot(d);
    const double disc = b * b - (oc.squaredNorm() - radius * radius);
    if (disc < 0) return false;
    const double q = std::sqrt(disc);
    double hit = -b - q;
    if (hit <= 0) hit = -b + q;
    if (hit <= 0) return false;
    *t = hit;
    *n = (o + hit * d - center).normalized();
    if (n->dot(d) > 0) *n = -*n;  // seen from inside
    return true;
  }
  const Eigen::Vector3d nn = normal.normalized();
  const double denom = nn.dot(d);
  if (denom == 0) return false;
  const double hit = nn.dot(point - o) / denom;
  if (hit <= 0) return false;
  *t = hit;
  *n = denom < 0 ? nn : Eigen::Vector3d(-nn);  // the renderer's diffuse surfaces are two-sided
  return true;
}

bool EstimateLightIntensity(const Camera& camera, const ReferenceGeometry& reference,
                            const Rgb& albedo, const Eigen::Vector3d& light_position,
                            const Image& photo, const Image* mask,
                            const LightCalibrationOptions& options, LightEstimate* estimate,
                            std::string* error) {
  if (photo.width != camera.width || photo.height != camera.height || photo.channels < 3) {
    *error = "the photo is " + std::to_string(photo.width) + "x" + std::to_string(photo.height) +
             "x" + std::to_string(photo.channels) + " but camera " + camera.name + " is " +
             std::to_string(camera.width) + "x" + std::to_string(camera.height) + " (RGB)";
    return false;
  }
  if (mask && (mask->width != photo.width || mask->height != photo.height)) {
    *error = "the mask is " + std::to_string(mask->width) + "x" + std::to_string(mask->height) +
             " but the photo is " + std::to_string(photo.width) + "x" +
             std::to_string(photo.height);
    return false;
  }
  const PinholeCamera pinhole(camera);
  const int n = std::max(1, options.subpixels);
  std::vector<Rgb> measured, factor;
  for (int y = 0; y < photo.height; ++y) {
    for (int x = 0; x < photo.width; ++x) {
      if (mask && mask->at(x, y, 0) == 0.f) continue;
      const Rgb c(photo.at(x, y, 0), photo.at(x, y, 1), photo.at(x, y, 2));
      if (!c.allFinite() || c.maxCoeff() >= options.max_value) continue;
      // g = mean over the footprint of ρ cosθ / (π r²): the pixel is used only when every ray of
      // the footprint meets the reference lit at cosθ >= min_cos (no silhouette, no terminator).
      double g = 0;
      bool usable = true;
      for (int j = 0; j < n && usable; ++j) {
        for (int i = 0; i < n && usable; ++i) {
          const Eigen::Vector3d d = pinhole.Direction(x + (i + 0.5) / n, y + (j + 0.5) / n);
          double t;
          Eigen::Vector3d normal;
          if (!reference.Intersect(pinhole.center(), d, &t, &normal)) {
            usable = false;
            break;
          }
          const Eigen::Vector3d to_light = light_position - (pinhole.center() + t * d);
          const double r2 = to_light.squaredNorm();
          const double cos_l = normal.dot(to_light) / std::sqrt(r2);
          if (cos_l < options.min_cos) {
            usable = false;
            break;
          }
          g += cos_l / (kPi * r2);
        }
      }
      if (!usable) continue;
      measured.push_back(c);
      factor.push_back(albedo * (g / (n * n)));
    }
  }
  if (measured.empty()) {
    *error = "no pixel of the photo sees the reference lit (at cos >= " +
             std::to_string(options.min_cos) +
             "): check the reference's geometry, the camera and the light's position";
    return false;
  }
  Rgb cg = Rgb::Zero(), gg = Rgb::Zero(), sum_c = Rgb::Zero();
  for (size_t p = 0; p < measured.size(); ++p) {
    cg += measured[p] * factor[p];
    gg += factor[p] * factor[p];
    sum_c += measured[p];
  }
  LightEstimate e;
  e.intensity = cg / gg;
  e.pixels = static_cast<int>(measured.size());
  double ss = 0;
  for (size_t p = 0; p < measured.size(); ++p) {
    ss += (measured[p] - e.intensity * factor[p]).square().sum();
  }
  const double mean_c = sum_c.sum() / (3.0 * measured.size());
  e.relative_rms = mean_c > 0 ? std::sqrt(ss / (3.0 * measured.size())) / mean_c : 0;
  *estimate = e;
  return true;
}

bool ReadLightCsv(const std::string& path, std::vector<LightRow>* rows, std::string* error) {
  std::string text;
  if (!ReadFile(path, &text, error)) return false;
  const std::string dir = std::filesystem::path(path).parent_path().string();
  static const char* kColumns[] = {"name", "x", "y", "z", "photo"};
  std::vector<LightRow> out;
  std::stringstream ss(text);
  std::string line;
  int line_number = 0;
  bool first_content = true;
  while (std::getline(ss, line)) {
    ++line_number;
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    std::vector<std::string> f;
    std::stringstream fs(trimmed);
    std::string field;
    while (std::getline(fs, field, ',')) f.push_back(Trim(field));
    if (trimmed.back() == ',') f.push_back("");
    double probe;
    const bool is_first = first_content;
    first_content = false;
    if (is_first && f.size() >= 2 && !ParseDouble(f[1], &probe)) continue;  // header
    const std::string where = path + ": line " + std::to_string(line_number) + ": ";
    if (f.size() != 5) {
      *error = where + std::to_string(f.size()) + " fields; expected name,x,y,z,photo";
      return false;
    }
    for (int k = 0; k < 5; ++k) {
      if (f[k].empty()) {
        *error = where + kColumns[k] + " is missing";
        return false;
      }
    }
    LightRow row;
    row.name = f[0];
    row.line = line_number;
    for (int k = 0; k < 3; ++k) {
      if (!ParseDouble(f[1 + k], &row.position[k])) {
        *error = where + kColumns[1 + k] + " = \"" + f[1 + k] + "\" is not a number (mm)";
        return false;
      }
    }
    row.photo = ResolvePath(dir, f[4]);
    for (const LightRow& other : out) {
      if (other.name == row.name) {
        *error = where + "name = \"" + row.name + "\" repeats line " + std::to_string(other.line);
        return false;
      }
    }
    out.push_back(row);
  }
  if (out.empty()) {
    *error = path + ": no light rows (expected name,x,y,z,photo)";
    return false;
  }
  *rows = std::move(out);
  return true;
}

}  // namespace ivory
