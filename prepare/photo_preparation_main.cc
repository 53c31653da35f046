#include "prepare/photo_preparation_main.h"

#include <gflags/gflags.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "data/file_util.h"
#include "data/image.h"
#include "data/json_reader.h"
#include "data/scene.h"
#include "prepare/highlight_mask.h"
#include "prepare/light_calibration.h"
#include "prepare/photo_radiometry.h"

DECLARE_string(out);

DEFINE_string(photos, "",
              "Photos to prepare, comma-separated: any format OpenImageIO reads (8/16-bit PNG, "
              "TIFF, JPEG decoded by their oiio:ColorSpace, untagged as sRGB; EXR/HDR linear; "
              "camera raw through LibRaw, linear). Writes STEM_linear.exr and STEM_valid.png "
              "(0 where a channel is saturated) beside each, or into --out. With --assemble: the "
              "scene's photos, named CAMERA_LIGHT[_linear].EXT.");
DEFINE_string(color_space, "",
              "--photos: decode every photo and the black frame as this colour space (sRGB, "
              "linear, GammaX.Y) instead of the file's oiio:ColorSpace (TIFFs carry none: a raw "
              "converter's linear 16-bit TIFF needs --color_space=linear).");
DEFINE_string(black_frame, "", "--photos: a black frame (lens capped, same size) to subtract.");
DEFINE_string(color_chart, "",
              "--photos: colour-chart CSV, one patch a line: [name,]measured_r,measured_g,"
              "measured_b,reference_r,reference_g,reference_b (measured: decoded, black-"
              "subtracted; reference: linear); a 3x3 matrix is fitted (>= 4 patches) and applied.");
DEFINE_double(saturation, 0.98,
              "--photos: a pixel with any channel's stored code at or above this fraction of "
              "full scale is invalid.");
DEFINE_bool(highlights, false,
            "--photos: also mask specular highlights (Mallick et al. 2005, SUV space): writes "
            "STEM_mask.png (user mask AND unsaturated AND not highlight) and STEM_highlights.png "
            "(the photo, highlights magenta).");
DEFINE_string(masks, "",
              "--highlights: the user's masks, comma-separated, one per photo or one for all "
              "(valid where the first channel is nonzero). With --assemble: masks named CAMERA "
              "or CAMERA_LIGHT[_valid|_mask], ANDed per photo.");
DEFINE_string(highlight_method, "auto",
              "--highlights: suv (Mallick's share (S - k|UV|)/S), spatial (the share of S above "
              "its grey-scale opening over the --highlight_window: near-white teeth, whose "
              "chroma is below the noise), or auto (both must exceed the threshold where the "
              "diffuse chroma 1/k >= --highlight_min_chroma, spatial alone otherwise).");
DEFINE_double(highlight_threshold, 0.25,
              "--highlights: a pixel is a highlight where its specular share exceeds this.");
DEFINE_int32(highlight_window, 0,
             "--highlights: the spatial share's opening is over (2N+1)^2 valid pixels; N >= 1, "
             "wider than a highlight, narrower than the tooth's diffuse features; 0: N from the "
             "mask (the median distance of its pixels to its border), which scales with the "
             "tooth's size in the photo.");
DEFINE_double(highlight_min_chroma, 0.2,
              "--highlights with --highlight_method=auto: the diffuse chroma 1/k from which the "
              "SUV share is trusted too.");
DEFINE_int32(highlight_smoothing, 1,
             "--highlights: S, U, V averaged over (2N+1)^2 valid pixels before the share is "
             "taken (noise in the small chroma of teeth); 0: per pixel.");
DEFINE_string(light_color, "1,1,1", "--highlights: the light's linear RGB colour (any scale).");
DEFINE_string(light_scene, "",
              "--highlights: take the light's colour from this JSON's lights[] (a scene.json or a "
              "lights.json) entry named --light.");
DEFINE_string(light, "", "--highlights with --light_scene: the light's name.");
DEFINE_string(light_positions, "",
              "Light calibration: CSV name,x,y,z,photo (mm, scene frame; the photo of the diffuse "
              "reference under that light, linear or decodable as --photos). Writes "
              "--out/lights.json: {\"lights\": [...]} in the scene's light layout.");
DEFINE_string(reference_sphere, "",
              "--light_positions: the reference sphere cx,cy,cz,radius (mm).");
DEFINE_string(reference_plane, "",
              "--light_positions: instead, the reference plane px,py,pz,nx,ny,nz (mm).");
DEFINE_string(reference_albedo, "", "--light_positions: the reference's Lambertian albedo r,g,b.");
DEFINE_string(reference_mask, "", "--light_positions: optional mask of the reference's pixels.");
DEFINE_string(cameras, "",
              "--light_positions: a scene.json or cameras.json whose cameras[] holds --camera; "
              "--assemble: the cameras.json.");
DEFINE_string(camera, "", "--light_positions: the camera's name (default: the only camera).");

namespace ivory {
namespace {

int Fail(const std::string& message, int code = 2) {
  std::fprintf(stderr, "ivory_prepare: %s\n", message.c_str());
  return code;
}

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// "a,b,c" of exactly n finite numbers, else an error naming the flag and the value.
bool ParseNumbers(const std::string& flag, const std::string& value, size_t n,
                  std::vector<double>* out, std::string* error) {
  std::vector<double> v;
  std::stringstream ss(value);
  std::string item;
  bool ok = true;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double d = std::strtod(item.c_str(), &end);
    if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(d)) ok = false;
    v.push_back(d);
  }
  if (!ok || v.size() != n) {
    *error =
        "--" + flag + "=" + value + ": expected " + std::to_string(n) + " comma-separated numbers";
    return false;
  }
  *out = v;
  return true;
}

bool ReadJsonFile(const std::string& path, Json* json, std::string* error) {
  std::string text;
  return ReadFile(path, &text, error) && ParseJsonText(text, path, json, error);
}

// The lights[] entry named `name` of `path`, through the scene validator.
bool LightColorFromScene(const std::string& path, const std::string& name, Eigen::Vector3d* color,
                         std::string* error) {
  Json json;
  if (!ReadJsonFile(path, &json, error)) return false;
  if (!json.is_object() || !json.contains("lights")) {
    *error = path + ": lights: missing";
    return false;
  }
  Json scene = Json::object();
  scene["format"] = "ivory.scene/1";
  scene["lights"] = json["lights"];
  SceneLoadOptions o;
  o.load_meshes = o.load_photos = false;
  Scene parsed;
  if (!ParseScene(scene.dump(), path, ".", o, &parsed, error)) return false;
  const int index = parsed.FindLight(name);
  if (index < 0) {
    *error = path + ": lights: no light named \"" + name + "\" (give --light=NAME)";
    return false;
  }
  *color = parsed.lights[index].intensity.matrix();
  return true;
}

bool LoadCamera(const std::string& path, const std::string& name, Camera* camera,
                std::string* error) {
  Json json;
  if (!ReadJsonFile(path, &json, error)) return false;
  if (!json.is_object() || !json.contains("cameras")) {
    *error = path + ": cameras: missing";
    return false;
  }
  Json scene = Json::object();
  scene["format"] = "ivory.scene/1";
  scene["cameras"] = json["cameras"];
  SceneLoadOptions o;
  o.load_meshes = o.load_photos = false;
  Scene parsed;
  if (!ParseScene(scene.dump(), path, ".", o, &parsed, error)) return false;
  if (name.empty()) {
    if (parsed.cameras.size() != 1) {
      *error = path + ": cameras: " + std::to_string(parsed.cameras.size()) +
               " cameras; give --camera=NAME";
      return false;
    }
    *camera = parsed.cameras[0];
    return true;
  }
  const int index = parsed.FindCamera(name);
  if (index < 0) {
    *error = path + ": cameras: no camera named \"" + name + "\"";
    return false;
  }
  *camera = parsed.cameras[index];
  return true;
}

std::string StemPath(const PreparedPhoto& p, const std::string& suffix) {
  std::string base =
      p.linear_exr.substr(0, p.linear_exr.size() - std::string("_linear.exr").size());
  return base + suffix;
}

int RunPhotos() {
  std::string error;
  const std::vector<std::string> photos = SplitList(FLAGS_photos);
  PhotoPreparationOptions options;
  options.black_frame = FLAGS_black_frame;
  options.color_chart = FLAGS_color_chart;
  options.saturation = FLAGS_saturation;
  options.color_space = FLAGS_color_space;
  options.out_dir = FLAGS_out;
  // Highlight inputs checked before PreparePhotos writes anything.
  HighlightOptions highlight;
  highlight.threshold = FLAGS_highlight_threshold;
  highlight.smoothing_radius = FLAGS_highlight_smoothing;
  highlight.window_radius = FLAGS_highlight_window;
  highlight.min_chroma = FLAGS_highlight_min_chroma;
  std::vector<Image> masks;
  const std::vector<std::string> mask_files = SplitList(FLAGS_masks);
  if (FLAGS_highlights) {
    if (!(highlight.threshold > 0 && highlight.threshold < 1)) {
      return Fail("--highlight_threshold=" + std::to_string(FLAGS_highlight_threshold) +
                  ": must be in (0, 1) (a share of the pixel's S)");
    }
    if (FLAGS_highlight_method == "auto") {
      highlight.method = HighlightMethod::kAuto;
    } else if (FLAGS_highlight_method == "suv") {
      highlight.method = HighlightMethod::kSuv;
    } else if (FLAGS_highlight_method == "spatial") {
      highlight.method = HighlightMethod::kSpatial;
    } else {
      return Fail("--highlight_method=" + FLAGS_highlight_method +
                  ": expected auto, suv or spatial");
    }
    if (highlight.window_radius < 0) {
      return Fail("--highlight_window=" + std::to_string(FLAGS_highlight_window) +
                  ": must be >= 1 (the opening's half-width in pixels) or 0 (from the mask)");
    }
    if (!FLAGS_light_scene.empty()) {
      if (!LightColorFromScene(FLAGS_light_scene, FLAGS_light, &highlight.light_color, &error)) {
        return Fail(error);
      }
    } else {
      std::vector<double> c;
      if (!ParseNumbers("light_color", FLAGS_light_color, 3, &c, &error)) return Fail(error);
      highlight.light_color = Eigen::Vector3d(c[0], c[1], c[2]);
    }
    if (!(highlight.light_color.minCoeff() >= 0 && highlight.light_color.maxCoeff() > 0)) {
      return Fail("light colour " + FLAGS_light_color + FLAGS_light_scene +
                  ": expected non-negative RGB, not all zero");
    }
    if (!mask_files.empty() && mask_files.size() != 1 && mask_files.size() != photos.size()) {
      return Fail("--masks=" + FLAGS_masks + ": " + std::to_string(mask_files.size()) +
                  " masks for " + std::to_string(photos.size()) + " photos (give one or one each)");
    }
    for (const std::string& m : mask_files) {
      Image mask;
      if (!ReadImageRaw(m, &mask, &error)) return Fail(error);
      masks.push_back(std::move(mask));
    }
    // Each mask at its photo's size, before anything is written.
    for (size_t i = 0; i < photos.size() && !masks.empty(); ++i) {
      PhotoCodes codes;
      if (!ReadPhotoCodes(photos[i], &codes, &error, FLAGS_color_space)) return Fail(error);
      const size_t m = masks.size() == 1 ? 0 : i;
      if (masks[m].width != codes.codes.width || masks[m].height != codes.codes.height) {
        return Fail(mask_files[m] + ": the mask is " + std::to_string(masks[m].width) + "x" +
                    std::to_string(masks[m].height) + " but " + photos[i] + " is " +
                    std::to_string(codes.codes.width) + "x" + std::to_string(codes.codes.height));
      }
    }
  } else if (!mask_files.empty()) {
    return Fail("--masks=" + FLAGS_masks + " is used by --highlights only");
  }
  PhotoPreparationReport report;
  if (!PreparePhotos(photos, options, &report, &error)) {
    // Inputs are all checked before the first write; a failure after that is the disk's.
    return Fail(error, error.find("cannot write") != std::string::npos ? 1 : 2);
  }
  if (report.has_matrix) {
    const Eigen::Matrix3d& m = report.matrix;
    std::fprintf(stderr,
                 "ivory_prepare: colour matrix from %d patches (RMS residual %.3g): [%.4f %.4f "
                 "%.4f; %.4f %.4f %.4f; %.4f %.4f %.4f]\n",
                 report.chart_patches, report.chart_rms, m(0, 0), m(0, 1), m(0, 2), m(1, 0),
                 m(1, 1), m(1, 2), m(2, 0), m(2, 1), m(2, 2));
  }
  for (size_t i = 0; i < report.photos.size(); ++i) {
    const PreparedPhoto& p = report.photos[i];
    std::fprintf(stderr, "ivory_prepare: %s (%s): %d saturated pixels -> %s, %s\n",
                 p.source.c_str(), p.transfer.name.c_str(), p.saturated_pixels,
                 p.linear_exr.c_str(), p.valid_png.c_str());
    if (!FLAGS_highlights) continue;
    Image linear, valid;
    if (!ReadImage(p.linear_exr, &linear, &error) || !ReadImageRaw(p.valid_png, &valid, &error)) {
      return Fail(error, 1);
    }
    const Image* user = masks.empty() ? nullptr : &masks[masks.size() == 1 ? 0 : i];
    // Valid: the user's mask AND unsaturated; highlights are then looked for inside it.
    for (int y = 0; y < valid.height; ++y) {
      for (int x = 0; x < valid.width; ++x) {
        if (user && user->at(x, y, 0) == 0.f) valid.at(x, y, 0) = 0.f;
      }
    }
    HighlightResult result;
    if (!DetectHighlights(linear, &valid, highlight, &result, &error)) {
      return Fail(p.source + ": " + error);
    }
    const std::string mask_png = StemPath(p, "_mask.png");
    const std::string check_png = StemPath(p, "_highlights.png");
    if (!WriteMaskPng(mask_png, result.valid, &error) ||
        !WritePng(check_png, HighlightCheckImage(linear, &valid, result), &error)) {
      return Fail(error, 1);
    }
    std::fprintf(stderr,
                 "ivory_prepare: %s: %d highlight pixels of %d valid (diffuse ratio k = %.4g; "
                 "%s; window radius %d) -> %s, %s\n",
                 p.source.c_str(), result.highlight_pixels, result.valid_pixels_in,
                 result.diffuse_ratio,
                 result.used_suv && result.used_spatial ? "SUV and spatial shares"
                 : result.used_suv                      ? "SUV share"
                                                        : "spatial share",
                 result.window_radius, mask_png.c_str(), check_png.c_str());
  }
  return 0;
}

int RunLights() {
  std::string error;
  if (FLAGS_out.empty()) return Fail("--light_positions needs --out=DIR (for DIR/lights.json)");
  if (FLAGS_reference_sphere.empty() == FLAGS_reference_plane.empty()) {
    return Fail(
        "--light_positions needs exactly one of --reference_sphere=cx,cy,cz,radius and "
        "--reference_plane=px,py,pz,nx,ny,nz");
  }
  ReferenceGeometry reference;
  std::vector<double> v;
  if (!FLAGS_reference_sphere.empty()) {
    if (!ParseNumbers("reference_sphere", FLAGS_reference_sphere, 4, &v, &error)) {
      return Fail(error);
    }
    reference.kind = ReferenceGeometry::kSphere;
    reference.center = Eigen::Vector3d(v[0], v[1], v[2]);
    reference.radius = v[3];
    if (!(reference.radius > 0)) {
      return Fail("--reference_sphere=" + FLAGS_reference_sphere + ": the radius must be > 0");
    }
  } else {
    if (!ParseNumbers("reference_plane", FLAGS_reference_plane, 6, &v, &error)) return Fail(error);
    reference.kind = ReferenceGeometry::kPlane;
    reference.point = Eigen::Vector3d(v[0], v[1], v[2]);
    reference.normal = Eigen::Vector3d(v[3], v[4], v[5]);
    if (!(reference.normal.norm() > 0)) {
      return Fail("--reference_plane=" + FLAGS_reference_plane + ": the normal is zero");
    }
  }
  if (!ParseNumbers("reference_albedo", FLAGS_reference_albedo, 3, &v, &error)) {
    return Fail(error);
  }
  const Rgb albedo(v[0], v[1], v[2]);
  if (!(albedo.minCoeff() > 0 && albedo.maxCoeff() <= 1)) {
    return Fail("--reference_albedo=" + FLAGS_reference_albedo + ": each channel in (0, 1]");
  }
  if (FLAGS_cameras.empty()) return Fail("--light_positions needs --cameras=FILE");
  Camera camera;
  if (!LoadCamera(FLAGS_cameras, FLAGS_camera, &camera, &error)) return Fail(error);
  Image mask;
  if (!FLAGS_reference_mask.empty()) {
    if (!ReadImageRaw(FLAGS_reference_mask, &mask, &error)) return Fail(error);
    if (mask.width != camera.width || mask.height != camera.height) {
      return Fail(FLAGS_reference_mask + ": the mask is " + std::to_string(mask.width) + "x" +
                  std::to_string(mask.height) + " but camera " + camera.name + " is " +
                  std::to_string(camera.width) + "x" + std::to_string(camera.height));
    }
  }
  std::vector<LightRow> rows;
  if (!ReadLightCsv(FLAGS_light_positions, &rows, &error)) return Fail(error);
  Json lights = Json::array();
  std::vector<LightEstimate> estimates;
  for (const LightRow& row : rows) {
    Image photo;
    if (!ReadImage(row.photo, &photo, &error)) {
      return Fail(FLAGS_light_positions + ": line " + std::to_string(row.line) + ": light " +
                  row.name + ": " + error);
    }
    LightEstimate e;
    if (!EstimateLightIntensity(camera, reference, albedo, row.position, photo,
                                FLAGS_reference_mask.empty() ? nullptr : &mask, {}, &e, &error)) {
      return Fail(row.photo + " (light " + row.name + "): " + error);
    }
    Json light = Json::object();
    light["name"] = row.name;
    light["position"] = Json::array({row.position.x(), row.position.y(), row.position.z()});
    light["intensity"] = Json::array({e.intensity[0], e.intensity[1], e.intensity[2]});
    lights.push_back(light);
    estimates.push_back(e);
  }
  // The fragment through the scene validator before it is written.
  Json scene = Json::object();
  scene["format"] = "ivory.scene/1";
  scene["lights"] = lights;
  SceneLoadOptions o;
  o.load_meshes = o.load_photos = false;
  Scene parsed;
  const std::string out_file = FLAGS_out + "/lights.json";
  if (!ParseScene(scene.dump(), out_file, FLAGS_out, o, &parsed, &error)) {
    return Fail("the estimated lights fail the scene validator: " + error);
  }
  Json fragment = Json::object();
  fragment["lights"] = lights;
  if (!MakeDirectories(FLAGS_out, &error) ||
      !WriteFileAtomic(out_file, fragment.dump(2) + "\n", &error)) {
    return Fail(error, 1);
  }
  for (size_t i = 0; i < rows.size(); ++i) {
    const LightEstimate& e = estimates[i];
    std::fprintf(stderr,
                 "ivory_prepare: light %s: intensity %.6g %.6g %.6g from %d pixels (relative RMS "
                 "residual %.3g)\n",
                 rows[i].name.c_str(), e.intensity[0], e.intensity[1], e.intensity[2], e.pixels,
                 e.relative_rms);
  }
  std::fprintf(stderr, "ivory_prepare: wrote %s\n", out_file.c_str());
  return 0;
}

}  // namespace

bool PhotoPreparationRequested() { return !FLAGS_photos.empty() || !FLAGS_light_positions.empty(); }

int PhotoPreparationMain() {
  if (!FLAGS_photos.empty() && !FLAGS_light_positions.empty()) {
    return Fail("--photos and --light_positions are separate runs: give one of them");
  }
  return FLAGS_photos.empty() ? RunLights() : RunPhotos();
}

}  // namespace ivory
