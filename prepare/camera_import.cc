#include "prepare/camera_import.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <set>
#include <sstream>
#include <tuple>

#include "data/file_util.h"

namespace ivory {
namespace {

constexpr char kDistortionFormat[] = "ivory.distortion/1";

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string ValueList(const std::vector<double>& v, int rows, int cols) {
  std::string s = std::to_string(rows) + "x" + std::to_string(cols) + " [";
  for (size_t i = 0; i < v.size() && i < 16; ++i) s += (i ? ", " : "") + Number(v[i]);
  if (v.size() > 16) s += ", ...";
  return s + "]";
}

// Rotation of the Rodrigues vector r: angle |r| about r / |r|.
Eigen::Matrix3d Rodrigues(const Eigen::Vector3d& r) {
  const double angle = r.norm();
  if (angle == 0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, r / angle).toRotationMatrix();
}

// ---------------------------------------------------------------------------------------------
// OpenCV FileStorage.

// A FileStorage node's numbers: an opencv-matrix (rows, cols, data), a sequence (flat, or of
// rows), or a single number.
bool NodeNumbers(const cv::FileNode& node, std::vector<double>* values, int* rows, int* cols) {
  values->clear();
  if (node.isMap()) {
    cv::Mat m;
    node >> m;
    if (m.empty() || m.channels() != 1) return false;
    cv::Mat d;
    m.convertTo(d, CV_64F);
    *rows = d.rows;
    *cols = d.cols;
    for (int i = 0; i < d.rows; ++i) {
      for (int j = 0; j < d.cols; ++j) values->push_back(d.at<double>(i, j));
    }
    return true;
  }
  if (node.isReal() || node.isInt()) {
    values->push_back(static_cast<double>(node));
    *rows = *cols = 1;
    return true;
  }
  if (!node.isSeq()) return false;
  *rows = static_cast<int>(node.size());
  *cols = 1;
  bool nested = false;
  for (size_t i = 0; i < node.size(); ++i) {
    const cv::FileNode e = node[static_cast<int>(i)];
    if (e.isSeq()) {
      if (i == 0) *cols = static_cast<int>(e.size());
      if ((i > 0 && !nested) || static_cast<int>(e.size()) != *cols) return false;
      nested = true;
      for (size_t j = 0; j < e.size(); ++j) {
        const cv::FileNode x = e[static_cast<int>(j)];
        if (!x.isReal() && !x.isInt()) return false;
        values->push_back(static_cast<double>(x));
      }
    } else if (e.isReal() || e.isInt()) {
      if (nested) return false;
      values->push_back(static_cast<double>(e));
    } else {
      return false;
    }
  }
  if (!nested) {  // a flat list is a column
    *rows = static_cast<int>(values->size());
    *cols = 1;
  }
  return true;
}

class OpenCvReader {
 public:
  OpenCvReader(const cv::FileStorage& fs, std::string path) : fs_(fs), path_(std::move(path)) {}

  // The first of `keys` present, or an empty node; *key set to its name.
  cv::FileNode Find(std::initializer_list<const char*> keys, std::string* key) const {
    for (const char* k : keys) {
      const cv::FileNode n = fs_[k];
      if (!n.empty() && !n.isNone()) {
        *key = k;
        return n;
      }
    }
    return cv::FileNode();
  }

  bool Numbers(const cv::FileNode& node, const std::string& key, std::vector<double>* values,
               int* rows, int* cols, std::string* error) const {
    if (!NodeNumbers(node, values, rows, cols)) {
      return Fail(key, "expected a matrix of numbers (an opencv-matrix or a list)", error);
    }
    for (double v : *values) {
      if (!std::isfinite(v))
        return Fail(key, ValueList(*values, *rows, *cols), "not finite", error);
    }
    return true;
  }

  bool Fail(const std::string& key, const std::string& message, std::string* error) const {
    *error = path_ + ": " + key + ": " + message;
    return false;
  }
  bool Fail(const std::string& key, const std::string& value, const std::string& message,
            std::string* error) const {
    *error = path_ + ": " + key + " = " + value + ": " + message;
    return false;
  }

 private:
  const cv::FileStorage& fs_;
  std::string path_;
};

// Empty when r is a rotation, else why not.
std::string RotationProblem(const Eigen::Matrix3d& r, double tolerance) {
  const double deviation = (r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(deviation <= tolerance)) {
    return "not a rotation: max |R R^T - I| = " + Number(deviation) + " > " + Number(tolerance);
  }
  if (r.determinant() < 0) return "not a rotation: determinant -1 (a reflection)";
  return "";
}

bool ReadOpenCvImpl(const cv::FileStorage& fs, const std::string& path, const std::string& name,
                    const CameraImportOptions& options, CalibratedCamera* out, std::string* error) {
  const OpenCvReader reader(fs, path);
  std::string key;
  std::vector<double> v;
  int rows = 0, cols = 0;
  CalibratedCamera c;
  c.source = path;
  c.camera.name = name;

  if (const cv::FileNode fisheye = fs["fisheye_model"]; !fisheye.empty() && !fisheye.isNone()) {
    if ((fisheye.isInt() || fisheye.isReal()) && static_cast<double>(fisheye) != 0) {
      return reader.Fail("fisheye_model", Number(static_cast<double>(fisheye)),
                         "cv::fisheye's distortion model is not supported (calibrate with "
                         "cv::calibrateCamera's model)",
                         error);
    }
  }

  // Intrinsics.
  const cv::FileNode k = reader.Find({"camera_matrix", "cameraMatrix", "K", "M"}, &key);
  if (k.empty()) {
    return reader.Fail("camera_matrix", "missing (also looked for cameraMatrix, K, M)", error);
  }
  if (!reader.Numbers(k, key, &v, &rows, &cols, error)) return false;
  if (rows != 3 || cols != 3) {
    return reader.Fail(key, ValueList(v, rows, cols), "expected a 3x3 camera matrix", error);
  }
  const Eigen::Matrix3d km =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(v.data());
  if (!(km(0, 0) > 0) || !(km(1, 1) > 0)) {
    return reader.Fail(key, ValueList(v, rows, cols),
                       "focal lengths fx = K[0][0] and fy = K[1][1] must be > 0", error);
  }
  if (km(0, 1) != 0) {
    return reader.Fail(key, ValueList(v, rows, cols),
                       "skew K[0][1] = " + Number(km(0, 1)) + ": ivory's pinhole has none", error);
  }
  if (km(1, 0) != 0 || km(2, 0) != 0 || km(2, 1) != 0 || km(2, 2) != 1) {
    return reader.Fail(key, ValueList(v, rows, cols),
                       "not a camera matrix [fx 0 cx; 0 fy cy; 0 0 1]", error);
  }
  c.camera.fx = km(0, 0);
  c.camera.fy = km(1, 1);
  // OpenCV's pixel centres are integers, ivory's are at +0.5 (camera_import.h).
  c.camera.cx = km(0, 2) + 0.5;
  c.camera.cy = km(1, 2) + 0.5;

  // Image size.
  const cv::FileNode w = fs["image_width"], h = fs["image_height"];
  const cv::FileNode size = reader.Find({"image_size", "imageSize"}, &key);
  if (!w.empty() && !w.isNone() && !h.empty() && !h.isNone()) {
    for (const auto& [node, k_name, dst] : {std::tuple(w, "image_width", &c.camera.width),
                                            std::tuple(h, "image_height", &c.camera.height)}) {
      if (!reader.Numbers(node, k_name, &v, &rows, &cols, error)) return false;
      if (v.size() != 1 || v[0] != std::floor(v[0]) || v[0] < 1 || v[0] > 1e6) {
        return reader.Fail(k_name, ValueList(v, rows, cols), "expected a positive integer", error);
      }
      *dst = static_cast<int>(v[0]);
    }
  } else if (!size.empty()) {
    if (!reader.Numbers(size, key, &v, &rows, &cols, error)) return false;
    if (v.size() != 2 || v[0] != std::floor(v[0]) || v[1] != std::floor(v[1]) || v[0] < 1 ||
        v[1] < 1 || v[0] > 1e6 || v[1] > 1e6) {
      return reader.Fail(key, ValueList(v, rows, cols),
                         "expected [width, height], positive integers", error);
    }
    c.camera.width = static_cast<int>(v[0]);
    c.camera.height = static_cast<int>(v[1]);
  } else {
    return reader.Fail("image_width", "missing: give image_width and image_height, or image_size",
                       error);
  }

  // Distortion.
  const cv::FileNode d =
      reader.Find({"distortion_coefficients", "dist_coeffs", "distCoeffs", "D"}, &key);
  if (!d.empty()) {
    if (!reader.Numbers(d, key, &v, &rows, &cols, error)) return false;
    const size_t n = v.size();
    if (n != 0 && n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
      return reader.Fail(key, ValueList(v, rows, cols),
                         "expected 4, 5, 8, 12 or 14 coefficients (OpenCV's k1 k2 p1 p2 [k3 [k4 "
                         "k5 k6 [s1 s2 s3 s4 [tx ty]]]])",
                         error);
    }
    if (n == 14 && (v[12] != 0 || v[13] != 0)) {
      return reader.Fail(key, ValueList(v, rows, cols),
                         "the tilted-sensor terms tx, ty are not supported (must be 0)", error);
    }
    for (size_t i = 0; i < n && i < LensDistortion::kCount; ++i)
      c.distortion.coefficients[i] = v[i];
  }

  // Extrinsics: world to camera.
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  if (options.opencv_view >= 0) {
    const cv::FileNode views = fs["extrinsic_parameters"];
    if (views.empty() || views.isNone()) {
      return reader.Fail("extrinsic_parameters",
                         "missing (view " + std::to_string(options.opencv_view) +
                             " was asked for: the per-view poses calibrateCamera's samples write)",
                         error);
    }
    if (!reader.Numbers(views, "extrinsic_parameters", &v, &rows, &cols, error)) return false;
    if (cols != 6) {
      return reader.Fail("extrinsic_parameters", ValueList(v, rows, cols),
                         "expected one row of 6 numbers (rvec, tvec) per view", error);
    }
    if (options.opencv_view >= rows) {
      return reader.Fail("extrinsic_parameters", ValueList(v, rows, cols),
                         "has " + std::to_string(rows) + " views, view " +
                             std::to_string(options.opencv_view) + " was asked for (0-based)",
                         error);
    }
    const double* row = v.data() + 6 * options.opencv_view;
    r = Rodrigues(Eigen::Vector3d(row[0], row[1], row[2]));
    t = Eigen::Vector3d(row[3], row[4], row[5]);
    c.camera.world_to_camera.leftCols<3>() = r;
    c.camera.world_to_camera.col(3) = t * options.scale_to_mm;
    *out = c;
    return true;
  }
  std::string rkey;
  const cv::FileNode rvec = fs["rvec"];
  const cv::FileNode rmat = fs["R"];
  const bool has_rvec = !rvec.empty() && !rvec.isNone(), has_r = !rmat.empty() && !rmat.isNone();
  if (has_rvec && has_r) {
    return reader.Fail("rvec", "both rvec and R are given: keep one", error);
  }
  if (has_rvec) {
    rkey = "rvec";
    if (!reader.Numbers(rvec, rkey, &v, &rows, &cols, error)) return false;
    if (v.size() != 3) {
      return reader.Fail(rkey, ValueList(v, rows, cols), "expected 3 numbers (Rodrigues)", error);
    }
    r = Rodrigues(Eigen::Vector3d(v[0], v[1], v[2]));
  } else if (has_r) {
    rkey = "R";
    if (!reader.Numbers(rmat, rkey, &v, &rows, &cols, error)) return false;
    if (rows != 3 || cols != 3) {
      return reader.Fail(rkey, ValueList(v, rows, cols), "expected a 3x3 rotation matrix", error);
    }
    r = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(v.data());
    const std::string problem = RotationProblem(r, options.orthonormal_tolerance);
    if (!problem.empty()) return reader.Fail(rkey, ValueList(v, rows, cols), problem, error);
  }
  const cv::FileNode tn = reader.Find({"tvec", "T"}, &key);
  if (!tn.empty()) {
    if (!reader.Numbers(tn, key, &v, &rows, &cols, error)) return false;
    if (v.size() != 3) {
      return reader.Fail(key, ValueList(v, rows, cols), "expected 3 numbers", error);
    }
    t = Eigen::Vector3d(v[0], v[1], v[2]);
  }
  c.camera.world_to_camera.leftCols<3>() = r;
  c.camera.world_to_camera.col(3) = t * options.scale_to_mm;
  *out = c;
  return true;
}

// ---------------------------------------------------------------------------------------------
// COLMAP text models.

struct ColmapCamera {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  LensDistortion distortion;
};

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r\n") - a + 1);
}

std::vector<std::string> Tokens(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  std::string t;
  while (in >> t) out.push_back(t);
  return out;
}

bool ParseDouble(const std::string& s, double* v) {
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' && std::isfinite(*v);
}

bool ParseInt(const std::string& s, long long* v) {
  char* end = nullptr;
  *v = std::strtoll(s.c_str(), &end, 10);
  return end != s.c_str() && *end == '\0';
}

bool ReadLines(const std::string& path, std::vector<std::string>* lines, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = path + ": cannot open";
    return false;
  }
  std::string line;
  while (std::getline(in, line)) lines->push_back(line);
  return true;
}

// Parameter names of each supported model, in cameras.txt's order.
const std::map<std::string, std::vector<const char*>>& ColmapModels() {
  static const auto* models = new std::map<std::string, std::vector<const char*>>{
      {"SIMPLE_PINHOLE", {"f", "cx", "cy"}},
      {"PINHOLE", {"fx", "fy", "cx", "cy"}},
      {"SIMPLE_RADIAL", {"f", "cx", "cy", "k"}},
      {"RADIAL", {"f", "cx", "cy", "k1", "k2"}},
      {"OPENCV", {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2"}},
      {"FULL_OPENCV", {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"}},
  };
  return *models;
}

bool ReadColmapCameras(const std::string& path, std::map<long long, ColmapCamera>* cameras,
                       std::string* error) {
  std::vector<std::string> lines;
  if (!ReadLines(path, &lines, error)) return false;
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string line = Trim(lines[i]);
    if (line.empty() || line[0] == '#') continue;
    const std::string where = path + " line " + std::to_string(i + 1);
    const std::vector<std::string> tok = Tokens(line);
    long long id = 0, width = 0, height = 0;
    if (tok.size() < 4 || !ParseInt(tok[0], &id)) {
      *error = where + ": expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS[], got \"" + line + "\"";
      return false;
    }
    const auto model = ColmapModels().find(tok[1]);
    if (model == ColmapModels().end()) {
      std::string names;
      for (const auto& [n, unused] : ColmapModels()) names += (names.empty() ? "" : ", ") + n;
      *error = where + ": camera " + tok[0] + ": MODEL = " + tok[1] +
               ": not supported (supported: " + names +
               "; re-run COLMAP with one of them, or undistort with colmap image_undistorter)";
      return false;
    }
    if (!ParseInt(tok[2], &width) || width < 1 || width > 1000000) {
      *error =
          where + ": camera " + tok[0] + ": WIDTH = " + tok[2] + ": expected a positive integer";
      return false;
    }
    if (!ParseInt(tok[3], &height) || height < 1 || height > 1000000) {
      *error =
          where + ": camera " + tok[0] + ": HEIGHT = " + tok[3] + ": expected a positive integer";
      return false;
    }
    const std::vector<const char*>& names = model->second;
    if (tok.size() != 4 + names.size()) {
      *error = where + ": camera " + tok[0] + ": model " + tok[1] + " has " +
               std::to_string(names.size()) + " parameters, the line has " +
               std::to_string(tok.size() - 4);
      return false;
    }
    std::map<std::string, double> p;
    for (size_t k = 0; k < names.size(); ++k) {
      double x = 0;
      if (!ParseDouble(tok[4 + k], &x)) {
        *error = where + ": camera " + tok[0] + ": " + names[k] + " = " + tok[4 + k] +
                 ": not a finite number";
        return false;
      }
      p[names[k]] = x;
    }
    ColmapCamera c;
    c.width = static_cast<int>(width);
    c.height = static_cast<int>(height);
    const bool single_focal = p.count("f") > 0;
    c.fx = single_focal ? p["f"] : p["fx"];
    c.fy = single_focal ? p["f"] : p["fy"];
    for (const char* f : {"f", "fx", "fy"}) {
      if (p.count(f) && !(p[f] > 0)) {
        *error = where + ": camera " + tok[0] + ": " + f + " = " + Number(p[f]) +
                 ": focal length must be > 0";
        return false;
      }
    }
    c.cx = p["cx"];  // COLMAP's pixel centres are ivory's: no shift
    c.cy = p["cy"];
    std::array<double, LensDistortion::kCount>& d = c.distortion.coefficients;
    const auto get = [&](const char* n) { return p.count(n) ? p[n] : 0.0; };
    d[0] = p.count("k") ? p["k"] : get("k1");
    d[1] = get("k2");
    d[2] = get("p1");
    d[3] = get("p2");
    d[4] = get("k3");
    d[5] = get("k4");
    d[6] = get("k5");
    d[7] = get("k6");
    if (!cameras->emplace(id, c).second) {
      *error = where + ": CAMERA_ID = " + tok[0] + ": repeated";
      return false;
    }
  }
  return true;
}

}  // namespace

bool LensDistortion::IsZero() const {
  for (double c : coefficients) {
    if (c != 0) return false;
  }
  return true;
}

void LensDistortion::Distort(double x, double y, double* xd, double* yd) const {
  const std::array<double, kCount>& c = coefficients;
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double radial =
      (1 + c[0] * r2 + c[1] * r4 + c[4] * r6) / (1 + c[5] * r2 + c[6] * r4 + c[7] * r6);
  *xd = x * radial + 2 * c[2] * x * y + c[3] * (r2 + 2 * x * x) + c[8] * r2 + c[9] * r4;
  *yd = y * radial + c[2] * (r2 + 2 * y * y) + 2 * c[3] * x * y + c[10] * r2 + c[11] * r4;
}

bool ReadOpenCvCalibration(const std::string& path, const std::string& name,
                           const CameraImportOptions& options, CalibratedCamera* out,
                           std::string* error) {
  if (!std::filesystem::is_regular_file(path)) {
    *error = path + ": no such file";
    return false;
  }
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ);
    if (!fs.isOpened()) {
      *error = path + ": not an OpenCV FileStorage file (YAML, XML or JSON)";
      return false;
    }
    return ReadOpenCvImpl(fs, path, name, options, out, error);
  } catch (const cv::Exception& e) {
    *error = path + ": cannot parse as an OpenCV FileStorage file (YAML, XML or JSON): " + e.err;
    return false;
  }
}

bool ReadColmapModel(const std::string& dir, const CameraImportOptions& options,
                     std::vector<CalibratedCamera>* out, std::string* error) {
  const std::string cameras_path = dir + "/cameras.txt", images_path = dir + "/images.txt";
  for (const std::string& p : {cameras_path, images_path}) {
    if (!std::filesystem::is_regular_file(p)) {
      const std::string bin = p.substr(0, p.size() - 3) + "bin";
      *error = p + ": no such file" +
               (std::filesystem::exists(bin)
                    ? " (the model is binary: convert it with colmap model_converter "
                      "--input_path=" +
                          dir + " --output_path=" + dir + " --output_type=TXT)"
                    : "");
      return false;
    }
  }
  std::map<long long, ColmapCamera> cameras;
  if (!ReadColmapCameras(cameras_path, &cameras, error)) return false;
  std::vector<std::string> lines;
  if (!ReadLines(images_path, &lines, error)) return false;
  std::vector<CalibratedCamera> result;
  std::map<std::string, std::string> names;  // camera name -> image file
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string line = Trim(lines[i]);
    if (line.empty() || line[0] == '#') continue;
    const std::string where = images_path + " line " + std::to_string(i + 1);
    const std::vector<std::string> tok = Tokens(line);
    static const char* kFields[] = {"IMAGE_ID", "QW", "QX", "QY", "QZ", "TX", "TY", "TZ"};
    double f[8];
    long long camera_id = 0;
    if (tok.size() < 10) {
      *error =
          where + ": expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME, got \"" + line + "\"";
      return false;
    }
    for (int k = 0; k < 8; ++k) {
      if (!ParseDouble(tok[k], &f[k])) {
        *error = where + ": " + kFields[k] + " = " + tok[k] + ": not a finite number";
        return false;
      }
    }
    if (!ParseInt(tok[8], &camera_id) || cameras.count(camera_id) == 0) {
      *error = where + ": CAMERA_ID = " + tok[8] + ": no such camera in " + cameras_path;
      return false;
    }
    // The name is the rest of the line (it may hold spaces).
    std::string image_name = line;
    for (int k = 0; k < 9; ++k) {
      image_name = Trim(image_name.substr(image_name.find_first_of(" \t")));
    }
    const std::string name = std::filesystem::path(image_name).stem().string();
    if (name.empty()) {
      *error = where + ": NAME = " + image_name + ": no file name to name the camera after";
      return false;
    }
    if (const auto it = names.find(name); it != names.end()) {
      *error = where + ": NAME = " + image_name + ": camera name \"" + name +
               "\" is already the name of image " + it->second;
      return false;
    }
    names[name] = image_name;
    const Eigen::Vector4d q(f[1], f[2], f[3], f[4]);
    if (!(std::abs(q.norm() - 1) <= options.quaternion_tolerance)) {
      *error = where + ": QW QX QY QZ = " + tok[1] + " " + tok[2] + " " + tok[3] + " " + tok[4] +
               ": not a unit quaternion (|q| = " + Number(q.norm()) + ", tolerance " +
               Number(options.quaternion_tolerance) + ")";
      return false;
    }
    // Eigen's constructor takes (w, x, y, z), COLMAP's order.
    const Eigen::Matrix3d r =
        Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
    const ColmapCamera& cc = cameras[camera_id];
    CalibratedCamera c;
    c.source = where;
    c.camera.name = name;
    c.camera.width = cc.width;
    c.camera.height = cc.height;
    c.camera.fx = cc.fx;
    c.camera.fy = cc.fy;
    c.camera.cx = cc.cx;
    c.camera.cy = cc.cy;
    c.camera.world_to_camera.leftCols<3>() = r;
    c.camera.world_to_camera.col(3) = Eigen::Vector3d(f[5], f[6], f[7]) * options.scale_to_mm;
    c.distortion = cc.distortion;
    result.push_back(c);
    ++i;  // the image's 2-D points line (possibly empty) follows
  }
  if (result.empty()) {
    *error = images_path + ": no images";
    return false;
  }
  *out = std::move(result);
  return true;
}

bool CamerasJson(const std::vector<CalibratedCamera>& cameras, const std::string& source,
                 std::string* text, std::string* error) {
  Scene scene;
  for (const CalibratedCamera& c : cameras) scene.cameras.push_back(c.camera);
  const std::string scene_text = SceneToJson(scene);
  Scene check;
  SceneLoadOptions o;
  o.load_meshes = false;
  o.load_photos = false;
  if (!ParseScene(scene_text, source, ".", o, &check, error)) return false;
  Json j = Json::object();
  j["cameras"] = Json::parse(scene_text)["cameras"];
  *text = j.dump(2) + "\n";
  return true;
}

std::string DistortionJson(const std::vector<CalibratedCamera>& cameras) {
  Json list = Json::array();
  for (const CalibratedCamera& c : cameras) {
    if (c.distortion.IsZero()) continue;
    Json j = Json::object();
    j["name"] = c.camera.name;
    j["width"] = c.camera.width;
    j["height"] = c.camera.height;
    j["fx"] = c.camera.fx;
    j["fy"] = c.camera.fy;
    j["cx"] = c.camera.cx;
    j["cy"] = c.camera.cy;
    j["model"] = "opencv";
    j["coefficients"] = c.distortion.coefficients;
    list.push_back(std::move(j));
  }
  Json root = Json::object();
  root["format"] = kDistortionFormat;
  root["coefficient_order"] = "k1 k2 p1 p2 k3 k4 k5 k6 s1 s2 s3 s4";
  root["cameras"] = std::move(list);
  return root.dump(2) + "\n";
}

bool ReadCalibrationDir(const std::string& dir, std::vector<CalibratedCamera>* out,
                        std::string* error) {
  const std::string cameras_path = dir + "/cameras.json";
  std::string text;
  Json root;
  if (!ReadFile(cameras_path, &text, error) || !ParseJsonText(text, cameras_path, &root, error)) {
    return false;
  }
  JsonReader r(cameras_path);
  if (!r.CheckObject(root, "", {"cameras"}) || r.Require(root, "", "cameras") == nullptr) {
    *error = r.error();
    return false;
  }
  Json scene_json = Json::object();
  scene_json["format"] = "ivory.scene/1";
  scene_json["cameras"] = root["cameras"];
  Scene scene;
  SceneLoadOptions o;
  o.load_meshes = false;
  o.load_photos = false;
  if (!ParseScene(scene_json.dump(), cameras_path, dir, o, &scene, error)) return false;
  std::vector<CalibratedCamera> cameras;
  for (const Camera& c : scene.cameras) {
    CalibratedCamera cc;
    cc.camera = c;
    cc.source = cameras_path;
    cameras.push_back(cc);
  }

  const std::string distortion_path = dir + "/distortion.json";
  if (std::filesystem::exists(distortion_path)) {
    Json d;
    if (!ReadFile(distortion_path, &text, error) ||
        !ParseJsonText(text, distortion_path, &d, error)) {
      return false;
    }
    JsonReader dr(distortion_path);
    std::string format;
    const Json* f = dr.Require(d, "", "format");
    if (!dr.CheckObject(d, "", {"format", "coefficient_order", "cameras"}) || f == nullptr ||
        !dr.ReadString(*f, "format", &format)) {
      *error = dr.error();
      return false;
    }
    if (format != kDistortionFormat) {
      dr.FailValue("format", *f, std::string("expected \"") + kDistortionFormat + "\"");
      *error = dr.error();
      return false;
    }
    const Json* list = dr.Require(d, "", "cameras");
    if (list == nullptr || !dr.CheckArray(*list, "cameras")) {
      *error = dr.error();
      return false;
    }
    for (size_t i = 0; i < list->size(); ++i) {
      const Json& e = (*list)[i];
      const std::string path = JoinIndex("cameras", i);
      std::string name;
      const Json* n = dr.Require(e, path, "name");
      if (!dr.CheckObject(
              e, path,
              {"name", "width", "height", "fx", "fy", "cx", "cy", "model", "coefficients"}) ||
          n == nullptr || !dr.ReadName(*n, JoinKey(path, "name"), &name)) {
        *error = dr.error();
        return false;
      }
      CalibratedCamera* target = nullptr;
      for (CalibratedCamera& c : cameras) {
        if (c.camera.name == name) target = &c;
      }
      if (target == nullptr) {
        dr.FailValue(JoinKey(path, "name"), *n, "no camera of that name in " + cameras_path);
        *error = dr.error();
        return false;
      }
      // The intrinsics the coefficients belong to must be cameras.json's.
      const Camera& cam = target->camera;
      const std::pair<const char*, double> fields[] = {{"width", cam.width}, {"height", cam.height},
                                                       {"fx", cam.fx},       {"fy", cam.fy},
                                                       {"cx", cam.cx},       {"cy", cam.cy}};
      for (const auto& [key, expected] : fields) {
        const Json* x = dr.Require(e, path, key);
        double value = 0;
        if (x == nullptr || !dr.ReadNumber(*x, JoinKey(path, key), Interval::Any(), &value)) {
          *error = dr.error();
          return false;
        }
        if (std::abs(value - expected) > 1e-9 * std::max(1.0, std::abs(expected))) {
          dr.FailValue(JoinKey(path, key), *x,
                       "differs from camera \"" + name + "\" in " + cameras_path + " (" +
                           Number(expected) + "): the sidecar belongs to another calibration");
          *error = dr.error();
          return false;
        }
      }
      const Json* model = dr.Require(e, path, "model");
      if (model == nullptr || !model->is_string() || *model != "opencv") {
        if (model != nullptr) dr.FailValue(JoinKey(path, "model"), *model, "expected \"opencv\"");
        *error = dr.error();
        return false;
      }
      const Json* coefficients = dr.Require(e, path, "coefficients");
      if (coefficients == nullptr ||
          !dr.ReadVector(*coefficients, JoinKey(path, "coefficients"), LensDistortion::kCount,
                         Interval::Any(), "12 distortion coefficients",
                         target->distortion.coefficients.data())) {
        *error = dr.error();
        return false;
      }
      target->source = distortion_path;
    }
  }
  *out = std::move(cameras);
  return true;
}

}  // namespace ivory
