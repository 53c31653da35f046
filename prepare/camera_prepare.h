// ivory_prepare's camera path (issue 18, part 1): imports OpenCV or COLMAP calibrations into
// DIR/cameras.json (+ DIR/distortion.json) and undistorts photos and masks to the written
// pinholes. prepare_main.cc only fills the options from its flags.
#ifndef IVORY_PREPARE_CAMERA_PREPARE_H_
#define IVORY_PREPARE_CAMERA_PREPARE_H_

#include <string>

namespace ivory {

struct CameraPrepareOptions {
  std::string opencv_calibration;  // FILE[,FILE...]: one camera each
  std::string camera_name;         // NAME[,NAME...] for them; default: each file's stem
  std::string colmap_model;        // DIR with cameras.txt and images.txt
  double scale_to_mm = 1.0;        // multiplies translations
  int opencv_view = -1;            // >= 0: extrinsics from that row of extrinsic_parameters
  std::string undistort_photos;    // FILE or glob pattern [,...]
  std::string undistort_masks;     // one per photo, or one for all; default: all pixels valid
  std::string photo_camera;        // camera of the photos; default: the only one, or the stem
  std::string calibration_dir;     // cameras.json + distortion.json; default: out
  std::string out;
};

// Whether any of the camera path's inputs is set (prepare_main dispatches on it).
bool WantsCameraPreparation(const CameraPrepareOptions& options);

// Runs the camera path; returns the exit status (0; 2 for bad input, naming the file, key and
// value, with nothing written; 1 when writing fails). Messages go to stderr.
int RunCameraPreparation(const CameraPrepareOptions& options);

}  // namespace ivory

#endif  // IVORY_PREPARE_CAMERA_PREPARE_H_
