// Images: linear float RGB(A) in memory; read through OpenImageIO (EXR/HDR linear, 8/16-bit
// PNG/JPEG/TIFF sRGB-decoded), written as linear EXR or sRGB PNG, atomically.
#ifndef IVORY_DATA_IMAGE_H_
#define IVORY_DATA_IMAGE_H_

#include <string>
#include <vector>

namespace ivory {

struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<float> pixels;  // row-major, interleaved: (y * width + x) * channels + c

  Image() = default;
  Image(int w, int h, int c) : width(w), height(h), channels(c), pixels(size_t(w) * h * c, 0.f) {}
  float& at(int x, int y, int c) { return pixels[(size_t(y) * width + x) * channels + c]; }
  float at(int x, int y, int c) const { return pixels[(size_t(y) * width + x) * channels + c]; }
};

// Reads any image OpenImageIO reads and returns it linear. 8- and 16-bit integer formats
// (PNG, JPEG, TIFF) are treated as sRGB-encoded and linearised; float formats are linear.
bool ReadImage(const std::string& path, Image* image, std::string* error);

// Reads an image without colour decoding: integer codes scaled to [0, 1], floats as stored. The
// reader for what WriteMaskPng writes.
bool ReadImageRaw(const std::string& path, Image* image, std::string* error);

// Linear float EXR (half is not used: photos keep their precision). Atomic.
bool WriteExr(const std::string& path, const Image& image, std::string* error);

// 8-bit sRGB PNG of a linear image, values clamped to [0, 1] after `exposure` scaling. Atomic.
bool WritePng(const std::string& path, const Image& image, std::string* error,
              float exposure = 1.f);

// 8-bit PNG written as is (no sRGB encoding), for masks. Atomic.
bool WriteMaskPng(const std::string& path, const Image& mask, std::string* error);

float SrgbToLinear(float v);
float LinearToSrgb(float v);

}  // namespace ivory

#endif  // IVORY_DATA_IMAGE_H_
