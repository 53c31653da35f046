#include "prepare/real_capture_writer.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <set>

#include "data/file_util.h"
#include "data/image.h"
#include "data/json_reader.h"

namespace ivory {
namespace {

namespace fs = std::filesystem;

// 8-bit RGB codes written through OpenImageIO, tagged sRGB, atomically.
bool WriteCodes(const std::string& path, int width, int height,
                const std::vector<unsigned char>& codes, const RealCaptureOptions& o,
                std::string* error) {
  const bool jpeg = o.format == "jpg";
  OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
  spec.attribute("oiio:ColorSpace", "sRGB");
  if (jpeg) {
    spec.attribute("Compression", "jpeg:" + std::to_string(o.jpeg_quality));
    spec.attribute("CompressionQuality", o.jpeg_quality);
    spec.attribute("jpeg:subsampling", "4:4:4");  // no chroma subsampling: colour kept per pixel
  }
  const std::string tmp = TemporaryPathFor(path) + fs::path(path).extension().string();
  auto out = OIIO::ImageOutput::create(jpeg ? "jpeg" : "png");
  if (!out || !out->open(tmp, spec) || !out->write_image(OIIO::TypeDesc::UINT8, codes.data()) ||
      !out->close()) {
    *error = "cannot write " + path + ": " + (out ? out->geterror() : OIIO::geterror());
    std::remove(tmp.c_str());
    return false;
  }
  return RenameFile(tmp, path, error);
}

bool CopyInto(const std::string& from, const std::string& to, std::string* error) {
  std::string bytes;
  return ReadFile(from, &bytes, error) && WriteFileAtomic(to, bytes, error);
}

Json Triple(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

// Mesh files of the scene moved to meshes/FILENAME in `out_dir` (copied), the scene's names
// rewritten. Two different sources of one file name are an error.
bool MoveMeshes(Scene* s, const std::string& out_dir, std::map<std::string, std::string>* copies,
                std::string* error) {
  auto move = [&](std::string* f) {
    if (f->empty()) return true;
    const std::string source = fs::absolute(ResolvePath(s->base_dir, *f)).lexically_normal();
    const std::string name = "meshes/" + fs::path(*f).filename().string();
    const std::string target = ResolvePath(out_dir, name);
    const auto found = copies->find(target);
    if (found != copies->end() && found->second != source) {
      *error = "two files named " + name + ": " + found->second + " and " + source;
      return false;
    }
    (*copies)[target] = source;
    *f = name;
    return true;
  };
  for (Tooth& t : s->teeth) {
    if (!move(&t.enamel_mesh_file) || !move(&t.dentin_mesh_file)) return false;
    for (std::string& m : t.dentin_mode_files) {
      if (!move(&m)) return false;
    }
    if (!move(&t.surface.texture_file)) return false;
  }
  for (Gums& g : s->gums) {
    if (!move(&g.mesh_file) || !move(&g.surface.texture_file)) return false;
  }
  for (DiffuseObject& d : s->diffuse) {
    if (!move(&d.mesh_file)) return false;
  }
  s->base_dir = out_dir;
  return true;
}

bool WriteOpenCvCalibration(const std::string& path, const Camera& c, std::string* error) {
  // OpenCV's pixel (0, 0) centre is ivory's (0.5, 0.5) (README, Cameras): cx, cy - 0.5.
  const cv::Matx33d k(c.fx, 0, c.cx - 0.5, 0, c.fy, c.cy - 0.5, 0, 0, 1);
  cv::Matx33d r;
  cv::Matx31d t;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r(i, j) = c.world_to_camera(i, j);
    t(i) = c.world_to_camera(i, 3);
  }
  const std::string tmp = TemporaryPathFor(path) + ".yml";  // FileStorage picks YAML by suffix
  try {
    cv::FileStorage fs(tmp, cv::FileStorage::WRITE);
    if (!fs.isOpened()) {
      *error = "cannot write " + path;
      return false;
    }
    fs << "image_width" << c.width << "image_height" << c.height;
    fs << "camera_matrix" << cv::Mat(k);
    fs << "distortion_coefficients" << cv::Mat::zeros(5, 1, CV_64F);
    fs << "R" << cv::Mat(r) << "T" << cv::Mat(t);
    fs.release();
  } catch (const cv::Exception& e) {
    std::remove(tmp.c_str());
    *error = "cannot write " + path + ": " + e.what();
    return false;
  }
  return RenameFile(tmp, path, error);
}

}  // namespace

int CameraCode(double v, int channel, const RealCaptureOptions& o) {
  const double black = SrgbToLinear(o.black_level_code / 255.f);
  const double x = o.exposure * o.white_balance[channel] * v + black;
  const double clamped = std::min(1.0, std::max(0.0, x));
  return static_cast<int>(std::lround(255.0 * LinearToSrgb(static_cast<float>(clamped))));
}

void ColorCheckerReference(std::vector<std::string>* names, std::vector<Eigen::Vector3d>* linear) {
  // The X-Rite ColorChecker Classic's published sRGB (D65) 8-bit values.
  static const struct {
    const char* name;
    int r, g, b;
  } kPatches[24] = {
      {"dark_skin", 115, 82, 68},   {"light_skin", 194, 150, 130},  {"blue_sky", 98, 122, 157},
      {"foliage", 87, 108, 67},     {"blue_flower", 133, 128, 177}, {"bluish_green", 103, 189, 170},
      {"orange", 214, 126, 44},     {"purplish_blue", 80, 91, 166}, {"moderate_red", 193, 90, 99},
      {"purple", 94, 60, 108},      {"yellow_green", 157, 188, 64}, {"orange_yellow", 224, 163, 46},
      {"blue", 56, 61, 150},        {"green", 70, 148, 73},         {"red", 175, 54, 60},
      {"yellow", 231, 199, 31},     {"magenta", 187, 86, 149},      {"cyan", 8, 133, 161},
      {"white", 243, 243, 242},     {"neutral_8", 200, 200, 200},   {"neutral_6.5", 160, 160, 160},
      {"neutral_5", 122, 122, 121}, {"neutral_3.5", 85, 85, 85},    {"black", 52, 52, 52},
  };
  names->clear();
  linear->clear();
  for (const auto& p : kPatches) {
    names->push_back(p.name);
    linear->emplace_back(SrgbToLinear(p.r / 255.f), SrgbToLinear(p.g / 255.f),
                         SrgbToLinear(p.b / 255.f));
  }
}

bool WriteRealCapture(const std::string& synth_scene, const std::string& out_dir,
                      const RealCaptureOptions& o, RealCaptureReport* report, std::string* error) {
  if (o.format != "jpg" && o.format != "png") {
    *error = "format " + o.format + ": expected jpg or png";
    return false;
  }
  if (!(o.exposure > 0) || !(o.white_balance.minCoeff() > 0) || o.black_level_code < 0 ||
      o.black_level_code > 64) {
    *error = "exposure and white-balance gains must be > 0, the black level a code in [0, 64]";
    return false;
  }
  Scene scene;
  SceneLoadOptions lo;
  lo.load_meshes = false;
  if (!LoadScene(synth_scene, lo, &scene, error)) return false;
  if (scene.cameras.empty() || scene.images.empty()) {
    *error = synth_scene + ": no cameras or no images";
    return false;
  }
  for (const Camera& c : scene.cameras) {
    if (c.width != scene.cameras[0].width || c.height != scene.cameras[0].height) {
      *error = synth_scene + ": camera " + c.name +
               " differs in size from the first: one black frame needs one size";
      return false;
    }
  }
  for (const Photo& p : scene.images) {
    if (p.image.width == 0) {
      *error = synth_scene + ": photo " + p.file + " of " + p.camera + ":" + p.light +
               " is missing (render the synthetic capture with --photos)";
      return false;
    }
  }
  const std::string truth_path = ResolvePath(scene.base_dir, "truth.json");
  Scene truth;
  const bool has_truth = fs::exists(truth_path);
  if (has_truth && !LoadScene(truth_path, {false, false}, &truth, error)) return false;

  for (const char* sub : {"photos", "calibration", "masks", "meshes"}) {
    if (!MakeDirectories(ResolvePath(out_dir, sub), error)) return false;
  }
  const int w = scene.cameras[0].width, h = scene.cameras[0].height;
  report->black_level = SrgbToLinear(o.black_level_code / 255.f);
  for (const Photo& p : scene.images) {
    std::vector<unsigned char> codes(size_t(w) * h * 3);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        for (int c = 0; c < 3; ++c) {
          const int code = CameraCode(p.image.at(x, y, std::min(c, p.image.channels - 1)), c, o);
          if (code >= 255) ++report->clipped_values;
          codes[(size_t(y) * w + x) * 3 + c] = static_cast<unsigned char>(code);
        }
      }
    }
    const std::string name = "photos/" + p.camera + "_" + p.light + "." + o.format;
    if (!WriteCodes(ResolvePath(out_dir, name), w, h, codes, o, error)) return false;
    ++report->photos;
  }
  const std::vector<unsigned char> dark(size_t(w) * h * 3,
                                        static_cast<unsigned char>(o.black_level_code));
  if (!WriteCodes(ResolvePath(out_dir, "black_frame." + o.format), w, h, dark, o, error)) {
    return false;
  }
  // The chart as this camera measures it: decoded codes minus the decoded black level.
  std::vector<std::string> names;
  std::vector<Eigen::Vector3d> reference;
  ColorCheckerReference(&names, &reference);
  std::string csv = "name,measured_r,measured_g,measured_b,reference_r,reference_g,reference_b\n";
  for (size_t i = 0; i < names.size(); ++i) {
    char line[256];
    double m[3];
    for (int c = 0; c < 3; ++c) {
      m[c] = SrgbToLinear(CameraCode(reference[i][c], c, o) / 255.f) - report->black_level;
    }
    std::snprintf(line, sizeof line, "%s,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", names[i].c_str(), m[0],
                  m[1], m[2], reference[i].x(), reference[i].y(), reference[i].z());
    csv += line;
  }
  if (!WriteFileAtomic(ResolvePath(out_dir, "color_chart.csv"), csv, error)) return false;
  for (const Camera& c : scene.cameras) {
    const std::string path = ResolvePath(out_dir, "calibration/" + c.name + ".yml");
    if (!WriteOpenCvCalibration(path, c, error)) return false;
    report->calibration_files.push_back(path);
  }
  Json lights = Json::array();
  for (const PointLight& l : scene.lights) {
    Json j = Json::object();
    j["name"] = l.name;
    j["position"] = Triple(l.position);
    j["intensity"] = Triple(l.intensity);
    lights.push_back(j);
  }
  if (!WriteFileAtomic(ResolvePath(out_dir, "lights.json"),
                       Json({{"lights", lights}}).dump(2) + "\n", error)) {
    return false;
  }
  std::set<std::string> masks;
  for (const Photo& p : scene.images) {
    if (p.mask_file.empty() || !masks.insert(p.camera).second) continue;
    if (!CopyInto(ResolvePath(scene.base_dir, p.mask_file),
                  ResolvePath(out_dir, "masks/" + p.camera + ".png"), error)) {
      return false;
    }
  }
  std::map<std::string, std::string> copies;
  if (!MoveMeshes(&scene, out_dir, &copies, error) ||
      (has_truth && !MoveMeshes(&truth, out_dir, &copies, error))) {
    return false;
  }
  for (const auto& [target, source] : copies) {
    if (!CopyInto(source, target, error)) return false;
  }
  const Json written = Json::parse(SceneToJson(scene));
  Json teeth = Json::object(), backdrop = Json::object();
  teeth["teeth"] = written["teeth"];
  backdrop["gums"] = written.value("gums", Json::array());
  backdrop["diffuse"] = written.value("diffuse", Json::array());
  if (!WriteFileAtomic(ResolvePath(out_dir, "tooth.json"), teeth.dump(2) + "\n", error) ||
      !WriteFileAtomic(ResolvePath(out_dir, "backdrop.json"), backdrop.dump(2) + "\n", error)) {
    return false;
  }
  if (has_truth) {
    truth.images.clear();  // the truth's parameters; its photos are the capture's
    if (!WriteScene(ResolvePath(out_dir, "truth.json"), truth, error)) return false;
  }
  return true;
}

bool ComparePreparedPhotos(const std::string& synth_scene, const std::string& prepared_scene,
                           const RealCaptureOptions* model, std::vector<PhotoAgreement>* per_photo,
                           double* overall, double* overall_floor, std::string* error) {
  Scene synth, prepared;
  const SceneLoadOptions photos_only{false, true};
  if (!LoadScene(synth_scene, photos_only, &synth, error) ||
      !LoadScene(prepared_scene, photos_only, &prepared, error)) {
    return false;
  }
  double all_diff = 0, all_ref = 0, all_floor = 0;
  const double black = model ? SrgbToLinear(model->black_level_code / 255.f) : 0;
  per_photo->clear();
  for (const Photo& p : prepared.images) {
    const Photo* s = nullptr;
    for (const Photo& q : synth.images) {
      if (q.camera == p.camera && q.light == p.light) s = &q;
    }
    if (s == nullptr) {
      *error = prepared_scene + ": " + p.camera + ":" + p.light + " is not in " + synth_scene;
      return false;
    }
    if (s->image.width != p.image.width || s->image.height != p.image.height) {
      *error = p.file + ": size differs from " + s->file;
      return false;
    }
    PhotoAgreement a;
    a.camera = p.camera;
    a.light = p.light;
    double diff = 0, ref = 0, floor = 0;
    for (int y = 0; y < p.image.height; ++y) {
      for (int x = 0; x < p.image.width; ++x) {
        if (!p.mask.pixels.empty() && p.mask.at(x, y, 0) == 0.f) continue;
        if (!s->mask.pixels.empty() && s->mask.at(x, y, 0) == 0.f) continue;
        ++a.valid_pixels;
        for (int c = 0; c < 3; ++c) {
          const double d = p.image.at(x, y, c) - s->image.at(x, y, c);
          diff += d * d;
          ref += double(s->image.at(x, y, c)) * s->image.at(x, y, c);
          if (model != nullptr) {
            const double v = s->image.at(x, y, c);
            const double decoded = SrgbToLinear(CameraCode(v, c, *model) / 255.f) - black;
            const double f = decoded / (model->exposure * model->white_balance[c]) - v;
            floor += f * f;
          }
        }
      }
    }
    a.relative_rms = ref > 0 ? std::sqrt(diff / ref) : 0;
    a.quantisation_floor = ref > 0 ? std::sqrt(floor / ref) : 0;
    all_floor += floor;
    all_diff += diff;
    all_ref += ref;
    per_photo->push_back(a);
  }
  *overall = all_ref > 0 ? std::sqrt(all_diff / all_ref) : 0;
  *overall_floor = all_ref > 0 ? std::sqrt(all_floor / all_ref) : 0;
  return true;
}

}  // namespace ivory
