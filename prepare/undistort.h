// Photos and masks of a lens with distortion resampled to the ideal pinhole of the same K
// (issue 18, part 1): the renderer keeps its exact pinhole rays (render/pinhole_camera.h) and
// its gradient tests, and the loss sees only pixels the lens really imaged (a valid-pixel mask).
#ifndef IVORY_PREPARE_UNDISTORT_H_
#define IVORY_PREPARE_UNDISTORT_H_

#include <Eigen/Core>
#include <string>

#include "data/image.h"
#include "prepare/camera_import.h"

namespace ivory {

// Where the ideal pinhole's image point (px, py) lies in the distorted photo, both in ivory's
// pixel coordinates (pixel (i, j) covers [i, i+1) x [j, j+1)). The output keeps the camera's
// K: normalise by K, distort, apply K again.
Eigen::Vector2d DistortedSource(const Camera& camera, const LensDistortion& distortion, double px,
                                double py);

// The smallest normalised radius in [0, r_max] at which r * radial(r) stops increasing, or
// infinity.
double FoldRadius(const LensDistortion& distortion, double r_max);

struct UndistortReport {
  int valid_pixels = 0;
  int outside_pixels = 0;          // source outside the photo
  int masked_pixels = 0;           // source inside, on (or interpolated from) an invalid mask pixel
  int folded_pixels = 0;           // beyond the radius where the radial model folds back
  double fold_radius = 0;          // that radius (normalised; infinity: not within the image)
  double max_displacement_px = 0;  // largest |source - pixel centre| over the image
};

// `photo` (any channel count) and its mask (nullptr: all valid; else a pixel is valid where
// its first channel is nonzero) at the camera's resolution, resampled bilinearly at each output
// pixel centre's source. `valid` gets 1 where the source lies inside the photo and every
// interpolation tap of nonzero weight is a valid pixel, and it lies inside the radius where the
// radial model r (1 + k1 r^2 + ...) / (1 + k4 r^2 + ...) stops increasing (beyond it the model
// folds back and maps a second, wrong ray onto the sensor); else 0 (and 0 in `undistorted`).
bool UndistortPhoto(const Image& photo, const Image* mask, const CalibratedCamera& camera,
                    Image* undistorted, Image* valid, UndistortReport* report, std::string* error);

}  // namespace ivory

#endif  // IVORY_PREPARE_UNDISTORT_H_
