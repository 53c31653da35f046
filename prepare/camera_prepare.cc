#include "prepare/camera_prepare.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "data/file_util.h"
#include "data/image.h"
#include "prepare/camera_import.h"
#include "prepare/file_list.h"
#include "prepare/undistort.h"

namespace ivory {
namespace {

int Fail(const std::string& message, int code = 2) {
  std::fprintf(stderr, "ivory_prepare: %s\n", message.c_str());
  return code;
}

std::string Stem(const std::string& path) { return std::filesystem::path(path).stem().string(); }

std::string Describe(const CalibratedCamera& c) {
  const Camera& k = c.camera;
  const Eigen::Vector3d centre =
      -k.world_to_camera.leftCols<3>().transpose() * k.world_to_camera.col(3);
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "camera %s: %dx%d, fx %.6g fy %.6g cx %.6g cy %.6g (ivory pixels), centre (%.6g, "
                "%.6g, %.6g) mm, ",
                k.name.c_str(), k.width, k.height, k.fx, k.fy, k.cx, k.cy, centre.x(), centre.y(),
                centre.z());
  std::string s = buf;
  if (c.distortion.IsZero()) return s + "no distortion";
  s += "distortion";
  static const char* kNames[LensDistortion::kCount] = {"k1", "k2", "p1", "p2", "k3", "k4",
                                                       "k5", "k6", "s1", "s2", "s3", "s4"};
  for (int i = 0; i < LensDistortion::kCount; ++i) {
    if (c.distortion.coefficients[i] == 0) continue;
    std::snprintf(buf, sizeof buf, " %s=%.6g", kNames[i], c.distortion.coefficients[i]);
    s += buf;
  }
  return s;
}

struct PhotoJob {
  std::string photo, mask;
  const CalibratedCamera* camera = nullptr;
  std::string out_photo, out_mask;
};

bool SamePath(const std::string& a, const std::string& b) {
  std::error_code ec;
  return std::filesystem::weakly_canonical(a, ec) == std::filesystem::weakly_canonical(b, ec);
}

// Reads a job's photo and mask and checks their size against the camera.
bool ReadJob(const PhotoJob& job, Image* photo, Image* mask, std::string* error) {
  if (!ReadImage(job.photo, photo, error)) return false;
  if (!job.mask.empty() && !ReadImageRaw(job.mask, mask, error)) return false;
  const Camera& c = job.camera->camera;
  const std::string expected = "camera \"" + c.name + "\" (" + job.camera->source +
                               ") has width = " + std::to_string(c.width) +
                               ", height = " + std::to_string(c.height);
  if (photo->width != c.width || photo->height != c.height) {
    *error = job.photo + ": image size " + std::to_string(photo->width) + "x" +
             std::to_string(photo->height) + " disagrees with the calibration: " + expected;
    return false;
  }
  if (!job.mask.empty() && (mask->width != c.width || mask->height != c.height)) {
    *error = job.mask + ": mask size " + std::to_string(mask->width) + "x" +
             std::to_string(mask->height) + " disagrees with the calibration: " + expected;
    return false;
  }
  return true;
}

}  // namespace

bool WantsCameraPreparation(const CameraPrepareOptions& o) {
  return !o.opencv_calibration.empty() || !o.colmap_model.empty() || !o.undistort_photos.empty();
}

int RunCameraPreparation(const CameraPrepareOptions& o) {
  std::string error;
  if (!(o.scale_to_mm > 0) || !std::isfinite(o.scale_to_mm)) {
    char value[32];
    std::snprintf(value, sizeof value, "%g", o.scale_to_mm);
    return Fail(std::string("--scale_to_mm=") + value +
                ": must be > 0 (millimetres per unit of the calibration's translations)");
  }
  if (o.out.empty()) return Fail("--out is required (the folder cameras.json is written to)");
  if (!o.opencv_calibration.empty() && !o.colmap_model.empty()) {
    return Fail("--opencv_calibration=" + o.opencv_calibration + " and --colmap_model=" +
                o.colmap_model + " are mutually exclusive: give one calibration");
  }
  if (!o.camera_name.empty() && o.opencv_calibration.empty()) {
    return Fail("--camera_name=" + o.camera_name +
                " names the cameras of --opencv_calibration (COLMAP's are named after their "
                "images)");
  }
  const bool importing = !o.opencv_calibration.empty() || !o.colmap_model.empty();
  if (importing && !o.calibration_dir.empty()) {
    return Fail("--calibration_dir=" + o.calibration_dir +
                " reads a calibration written earlier; this run imports one (--opencv_calibration "
                "or --colmap_model): drop one of them");
  }
  if (!importing && o.scale_to_mm != 1.0) {
    return Fail(
        "--scale_to_mm applies to an import (--opencv_calibration or --colmap_model); "
        "the cameras in --calibration_dir are in mm already");
  }
  if (o.opencv_view >= 0 && o.opencv_calibration.empty()) {
    return Fail("--opencv_view=" + std::to_string(o.opencv_view) +
                " picks a view of --opencv_calibration's extrinsic_parameters");
  }
  CameraImportOptions import;
  import.scale_to_mm = o.scale_to_mm;
  import.opencv_view = o.opencv_view;

  // 1. The cameras: imported now, or read back from an earlier run.
  std::vector<CalibratedCamera> cameras;
  if (!o.opencv_calibration.empty()) {
    const std::vector<std::string> files = SplitList(o.opencv_calibration);
    const std::vector<std::string> names = SplitList(o.camera_name);
    if (!names.empty() && names.size() != files.size()) {
      return Fail("--camera_name=" + o.camera_name + ": " + std::to_string(names.size()) +
                  " name(s) for " + std::to_string(files.size()) + " --opencv_calibration file(s)");
    }
    for (size_t i = 0; i < files.size(); ++i) {
      CalibratedCamera c;
      const std::string name = names.empty() ? Stem(files[i]) : names[i];
      if (!ReadOpenCvCalibration(files[i], name, import, &c, &error)) return Fail(error);
      cameras.push_back(c);
    }
  } else if (!o.colmap_model.empty()) {
    if (!ReadColmapModel(o.colmap_model, import, &cameras, &error)) return Fail(error);
  } else {
    const std::string dir = o.calibration_dir.empty() ? o.out : o.calibration_dir;
    if (!ReadCalibrationDir(dir, &cameras, &error)) {
      return Fail(error +
                  " (--undistort_photos needs the cameras.json and distortion.json an "
                  "earlier --opencv_calibration or --colmap_model run wrote there)");
    }
  }
  std::string cameras_text;
  const std::string source = o.opencv_calibration.empty() ? o.colmap_model : o.opencv_calibration;
  if (importing && !CamerasJson(cameras, source, &cameras_text, &error)) return Fail(error);

  // 2. The photos to undistort, each paired with its camera, all checked before any write.
  std::vector<PhotoJob> jobs;
  if (!o.undistort_photos.empty()) {
    std::vector<std::string> photos, masks;
    if (!ExpandFileList("undistort_photos", o.undistort_photos, &photos, &error) ||
        !ExpandFileList("undistort_masks", o.undistort_masks, &masks, &error)) {
      return Fail(error);
    }
    if (photos.empty()) return Fail("--undistort_photos=" + o.undistort_photos + ": no photo");
    if (!masks.empty() && masks.size() != 1 && masks.size() != photos.size()) {
      return Fail("--undistort_masks=" + o.undistort_masks + ": " + std::to_string(masks.size()) +
                  " masks for " + std::to_string(photos.size()) +
                  " photos (give one per photo, or one for all)");
    }
    for (size_t i = 0; i < photos.size(); ++i) {
      PhotoJob job;
      job.photo = photos[i];
      if (!masks.empty()) job.mask = masks.size() == 1 ? masks[0] : masks[i];
      const std::string wanted = !o.photo_camera.empty() ? o.photo_camera
                                 : cameras.size() == 1   ? cameras[0].camera.name
                                                         : Stem(job.photo);
      for (const CalibratedCamera& c : cameras) {
        if (c.camera.name == wanted) job.camera = &c;
      }
      if (job.camera == nullptr) {
        std::string list;
        for (const CalibratedCamera& c : cameras)
          list += (list.empty() ? "" : ", ") + c.camera.name;
        return Fail(job.photo + ": " +
                    (o.photo_camera.empty() ? "no camera named after the photo (\"" + wanted +
                                                  "\"); name it with "
                                                  "--photo_camera"
                                            : "--photo_camera=" + wanted + ": no such camera") +
                    " (cameras: " + list + ")");
      }
      job.out_photo = o.out + "/undistorted/" + Stem(job.photo) + ".exr";
      job.out_mask = o.out + "/undistorted/" + Stem(job.photo) + "_valid.png";
      for (const PhotoJob& other : jobs) {
        if (other.out_photo == job.out_photo) {
          return Fail(job.photo + " and " + other.photo + " would both be written to " +
                      job.out_photo + " (photos need distinct file names)");
        }
      }
      for (const std::string& input : {job.photo, job.mask}) {
        if (!input.empty() && (SamePath(input, job.out_photo) || SamePath(input, job.out_mask))) {
          return Fail(input +
                      ": would be overwritten by its own undistortion; write to another "
                      "--out");
        }
      }
      jobs.push_back(job);
    }
    for (const PhotoJob& job : jobs) {
      Image photo, mask;
      if (!ReadJob(job, &photo, &mask, &error)) return Fail(error);
    }
  }

  // 3. Writes.
  if (!MakeDirectories(o.out, &error)) return Fail(error, 1);
  if (importing) {
    if (!WriteFileAtomic(o.out + "/cameras.json", cameras_text, &error) ||
        !WriteFileAtomic(o.out + "/distortion.json", DistortionJson(cameras), &error)) {
      return Fail(error, 1);
    }
    int distorted = 0;
    for (const CalibratedCamera& c : cameras) {
      std::fprintf(stderr, "ivory_prepare: %s\n", Describe(c).c_str());
      distorted += c.distortion.IsZero() ? 0 : 1;
    }
    std::fprintf(stderr,
                 "ivory_prepare: wrote %s/cameras.json (%zu camera(s)) and %s/distortion.json "
                 "(%d with lens distortion: undistort their photos with --undistort_photos)\n",
                 o.out.c_str(), cameras.size(), o.out.c_str(), distorted);
  }
  bool any_distorted = false;
  for (const PhotoJob& job : jobs) any_distorted |= !job.camera->distortion.IsZero();
  if (any_distorted && !MakeDirectories(o.out + "/undistorted", &error)) return Fail(error, 1);
  for (const PhotoJob& job : jobs) {
    Image photo, mask, undistorted, valid;
    if (!ReadJob(job, &photo, &mask, &error)) return Fail(error);
    if (job.camera->distortion.IsZero()) {
      std::fprintf(stderr,
                   "ivory_prepare: %s: camera %s has no lens distortion: the photo is its "
                   "pinhole image as it is (nothing written)\n",
                   job.photo.c_str(), job.camera->camera.name.c_str());
      continue;
    }
    UndistortReport report;
    if (!UndistortPhoto(photo, job.mask.empty() ? nullptr : &mask, *job.camera, &undistorted,
                        &valid, &report, &error)) {
      return Fail(job.photo + ": " + error);
    }
    if (!WriteExr(job.out_photo, undistorted, &error) ||
        !WriteMaskPng(job.out_mask, valid, &error)) {
      return Fail(error, 1);
    }
    std::fprintf(stderr,
                 "ivory_prepare: %s -> %s, %s: %d valid pixels, %d outside the photo, %d on "
                 "invalid mask pixels, %d beyond the radial model's fold; largest displacement "
                 "%.3f px\n",
                 job.photo.c_str(), job.out_photo.c_str(), job.out_mask.c_str(),
                 report.valid_pixels, report.outside_pixels, report.masked_pixels,
                 report.folded_pixels, report.max_displacement_px);
  }
  return 0;
}

}  // namespace ivory
