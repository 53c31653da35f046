// Photos as a camera writes them made into ivory's linear photos (issue 18, part 2): read through
// OpenImageIO (8/16-bit PNG, TIFF, JPEG; EXR; camera raw through OIIO's LibRaw plugin), decoded
// by the file's colour space, a black frame subtracted, a 3x3 colour-correction matrix from a
// colour chart applied, and clipped pixels marked invalid.
//
// Order of operations, per pixel p and channel c (code = the stored value, integers scaled to
// [0, 1] of full scale, floats as stored):
//   valid(p)  = every channel's code < saturation            (before anything else: clipping is
//                                                             a property of the sensor's codes)
//   linear    = Decode(code)  by the file's colour space (sRGB curve, a pure gamma, or linear)
//   dark      = linear - Decode(black frame's code)           (optional)
//   corrected = M dark                                         (optional; M from the chart)
// The chart's "measured" RGB are taken to be in the `dark` space (decoded, black subtracted), so
// a chart photo prepared without --color_chart gives the numbers to put in it.
#ifndef IVORY_PREPARE_PHOTO_RADIOMETRY_H_
#define IVORY_PREPARE_PHOTO_RADIOMETRY_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "data/image.h"

namespace ivory {

// How a file's codes map to linear values.
struct Transfer {
  enum Kind { kLinear, kSrgb, kGamma } kind = kLinear;
  double gamma = 1.0;  // kGamma: linear = code^gamma
  std::string name;    // what the file said (oiio:ColorSpace), or the default taken
};

// A photo's stored codes and what they mean.
struct PhotoCodes {
  Image codes;         // integers scaled to [0, 1] of full scale; floats as stored
  Transfer transfer;   // from oiio:ColorSpace
  std::string format;  // OIIO's format name ("png", "raw", ...)
  int bits = 0;        // bits per stored channel (8, 16, 32 ...)
  bool is_float = false;
};

// The transfer of OIIO's oiio:ColorSpace value: "sRGB" (any case) -> sRGB; "Linear", "linear",
// "scene_linear", "lin_srgb", "lin_rec709", "Raw" -> linear; "GammaX.Y" -> gamma X.Y. An empty
// value means what ivory's scene format says: integer formats are sRGB, float formats linear.
// False (error names the value) for anything else (AdobeRGB, Rec709 video curves, ...).
bool TransferOfColorSpace(const std::string& color_space, bool is_float, Transfer* transfer,
                          std::string* error);

// Reads `path`'s codes. Camera raw files are demosaiced by LibRaw into linear sRGB primaries
// (raw:ColorSpace "linear", 16 bits). Errors name the file.
// `color_space`, when not empty, replaces the file's oiio:ColorSpace (TIFF has no tag for it:
// a linear 16-bit TIFF of a raw converter reads as untagged, i.e. sRGB, unless told "linear").
bool ReadPhotoCodes(const std::string& path, PhotoCodes* photo, std::string* error,
                    const std::string& color_space = "");

// The linear image of `photo`'s codes (alpha, if any, is dropped: photos are RGB; a one-channel
// photo is repeated into R, G, B).
Image LinearRgb(const PhotoCodes& photo);

// One channel: 1 where every colour channel's code is below `saturation` (a fraction of the full
// code scale, e.g. 0.98), 0 where any is at or above it.
Image UnsaturatedMask(const PhotoCodes& photo, double saturation);

// image -= black, per pixel and channel. False (error names both files and sizes) when the sizes
// differ.
bool SubtractBlackFrame(const Image& black, const std::string& black_path,
                        const std::string& photo_path, Image* image, std::string* error);

// A colour chart: per patch its measured RGB (in the photo's decoded, black-subtracted space) and
// its reference linear RGB.
struct ColorChart {
  std::vector<std::string> names;
  std::vector<Eigen::Vector3d> measured, reference;
};

// CSV, one patch a line: `name,measured_r,measured_g,measured_b,reference_r,reference_g,
// reference_b` (the name may be left out: six numbers). A first line that is not numbers is a
// header; blank lines and lines starting with '#' are skipped. Errors name the file, the line
// and the field.
bool ReadColorChart(const std::string& path, ColorChart* chart, std::string* error);

// The 3x3 matrix M minimising Σ_patches |M measured - reference|² (linear least squares, one
// row of M per output channel). Needs at least 4 patches whose measured colours span RGB (rank
// 3); else false with an error naming `source`. *rms_residual: the RMS over patches and channels
// of M measured - reference.
bool FitColorMatrix(const ColorChart& chart, const std::string& source, Eigen::Matrix3d* matrix,
                    double* rms_residual, std::string* error);

// pixel <- M pixel.
void ApplyColorMatrix(const Eigen::Matrix3d& matrix, Image* rgb);

struct PhotoPreparationOptions {
  std::string black_frame;   // optional
  std::string color_chart;   // optional CSV
  double saturation = 0.98;  // fraction of the full code scale
  std::string color_space;   // empty: each file's oiio:ColorSpace; else e.g. "linear", "sRGB"
  std::string out_dir;       // empty: beside each photo
};

// What was written for one photo.
struct PreparedPhoto {
  std::string source;
  std::string linear_exr;  // <stem>_linear.exr
  std::string valid_png;   // <stem>_valid.png: 1 (255) valid, 0 saturated
  int saturated_pixels = 0;
  Transfer transfer;
};

struct PhotoPreparationReport {
  std::vector<PreparedPhoto> photos;
  bool has_matrix = false;
  Eigen::Matrix3d matrix = Eigen::Matrix3d::Identity();
  double chart_rms = 0;
  int chart_patches = 0;
};

// The output names of `photo` (never an input: an input among them is an error).
std::string LinearExrPathFor(const std::string& photo, const std::string& out_dir);
std::string ValidMaskPathFor(const std::string& photo, const std::string& out_dir);

// Reads and checks every input (photos, black frame, chart) before writing anything, then
// writes each photo's linear EXR and valid-pixel mask atomically. Errors name the file.
bool PreparePhotos(const std::vector<std::string>& photos, const PhotoPreparationOptions& options,
                   PhotoPreparationReport* report, std::string* error);

}  // namespace ivory

#endif  // IVORY_PREPARE_PHOTO_RADIOMETRY_H_
