#include "data/image.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "data/file_util.h"

namespace ivory {
namespace {

// A temporary file beside `path` that keeps its extension last ("a.exr" -> "a.exr.tmp.P.N.exr"),
// for code that infers the format from the name.
std::string TemporaryImagePathFor(const std::string& path) {
  return TemporaryPathFor(path) + std::filesystem::path(path).extension().string();
}

std::string OiioError(const std::string& own) {
  std::string global = OIIO::geterror();
  if (own.empty()) return global.empty() ? "unknown OpenImageIO error" : global;
  return global.empty() ? own : own + "; " + global;
}

bool IsFloatFormat(OIIO::TypeDesc t) {
  return t.basetype == OIIO::TypeDesc::FLOAT || t.basetype == OIIO::TypeDesc::HALF ||
         t.basetype == OIIO::TypeDesc::DOUBLE;
}

bool ReadImageImpl(const std::string& path, bool decode_srgb, Image* image, std::string* error) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    *error = path + ": no such file";
    return false;
  }
  // PNG stores unassociated alpha; without this OIIO would premultiply colour by alpha on read.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path, &config);
  if (!in) {
    *error = path + ": cannot read image: " + OiioError("");
    return false;
  }
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.deep || spec.depth > 1) {
    *error = path + ": deep and volume images are not supported";
    return false;
  }
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) {
    *error = path + ": empty image";
    return false;
  }
  Image img(spec.width, spec.height, spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, img.pixels.data())) {
    *error = path + ": cannot read image: " + OiioError(in->geterror());
    return false;
  }
  in->close();
  if (decode_srgb && !IsFloatFormat(spec.format)) {
    // Integer images are sRGB-encoded colour, except alpha, which is linear coverage.
    std::vector<char> is_color(spec.nchannels, 1);
    if (spec.alpha_channel >= 0 && spec.alpha_channel < spec.nchannels) {
      is_color[spec.alpha_channel] = 0;
    }
    for (int c = 0; c < spec.nchannels && c < static_cast<int>(spec.channelnames.size()); ++c) {
      const std::string& name = spec.channelnames[c];
      if (name == "A" || name == "Alpha" || name == "alpha") is_color[c] = 0;
    }
    const size_t num_pixels = size_t(img.width) * img.height;
    for (size_t p = 0; p < num_pixels; ++p) {
      for (int c = 0; c < img.channels; ++c) {
        float& v = img.pixels[p * img.channels + c];
        if (is_color[c]) v = SrgbToLinear(v);
      }
    }
  }
  *image = std::move(img);
  return true;
}

bool CheckImage(const std::string& path, const Image& image, std::string* error) {
  if (image.width <= 0 || image.height <= 0 || image.channels <= 0 ||
      image.pixels.size() != size_t(image.width) * image.height * image.channels) {
    *error = "cannot write " + path + ": malformed image (" + std::to_string(image.width) + "x" +
             std::to_string(image.height) + "x" + std::to_string(image.channels) + ", " +
             std::to_string(image.pixels.size()) + " values)";
    return false;
  }
  return true;
}

// Channel names and alpha index by channel count: Y, YA, RGB, RGBA (extra channels numbered).
void NameChannels(OIIO::ImageSpec* spec) {
  const int n = spec->nchannels;
  spec->channelnames.clear();
  if (n == 1) {
    spec->channelnames = {"Y"};
  } else if (n == 2) {
    spec->channelnames = {"Y", "A"};
    spec->alpha_channel = 1;
  } else {
    const char* rgba[] = {"R", "G", "B", "A"};
    for (int c = 0; c < n; ++c) {
      spec->channelnames.push_back(c < 4 ? rgba[c] : "C" + std::to_string(c));
    }
    spec->alpha_channel = n >= 4 ? 3 : -1;
  }
}

// Writes `data` (in `type`) through a temporary file and a rename.
bool WriteAtomic(const std::string& path, const char* format, const OIIO::ImageSpec& spec,
                 OIIO::TypeDesc type, const void* data, std::string* error) {
  const std::string tmp = TemporaryImagePathFor(path);
  auto out = OIIO::ImageOutput::create(format);
  if (!out) {
    *error = "cannot write " + path + ": " + OiioError("");
    return false;
  }
  if (!out->open(tmp, spec)) {
    *error = "cannot write " + path + ": " + OiioError(out->geterror());
    std::remove(tmp.c_str());
    return false;
  }
  const bool written = out->write_image(type, data);
  const bool closed = out->close();
  if (!written || !closed) {
    *error = "cannot write " + path + ": " + OiioError(out->geterror());
    std::remove(tmp.c_str());
    return false;
  }
  return RenameFile(tmp, path, error);
}

unsigned char ToByte(float v) {
  if (!(v > 0.f)) return 0;  // NaN too
  if (v >= 1.f) return 255;
  return static_cast<unsigned char>(std::lround(v * 255.f));
}

}  // namespace

bool ReadImage(const std::string& path, Image* image, std::string* error) {
  return ReadImageImpl(path, /*decode_srgb=*/true, image, error);
}

bool ReadImageRaw(const std::string& path, Image* image, std::string* error) {
  return ReadImageImpl(path, /*decode_srgb=*/false, image, error);
}

bool WriteExr(const std::string& path, const Image& image, std::string* error) {
  if (!CheckImage(path, image, error)) return false;
  OIIO::ImageSpec spec(image.width, image.height, image.channels, OIIO::TypeDesc::FLOAT);
  NameChannels(&spec);
  spec.attribute("compression", "zip");  // lossless
  return WriteAtomic(path, "openexr", spec, OIIO::TypeDesc::FLOAT, image.pixels.data(), error);
}

bool WritePng(const std::string& path, const Image& image, std::string* error, float exposure) {
  if (!CheckImage(path, image, error)) return false;
  if (image.channels > 4) {
    *error = "cannot write " + path + ": PNG takes 1 to 4 channels, the image has " +
             std::to_string(image.channels);
    return false;
  }
  OIIO::ImageSpec spec(image.width, image.height, image.channels, OIIO::TypeDesc::UINT8);
  NameChannels(&spec);
  spec.attribute("oiio:ColorSpace", "sRGB");
  // Our pixels are not premultiplied: stop OIIO dividing colour by alpha on write.
  spec.attribute("oiio:UnassociatedAlpha", 1);
  // Colour channels exposed, clamped and sRGB-encoded by OpenImageIO; alpha (the last channel of
  // YA and RGBA) is coverage: neither exposed nor encoded.
  namespace IBA = OIIO::ImageBufAlgo;
  const int alpha = spec.alpha_channel;
  const int num_colors = alpha >= 0 ? image.channels - 1 : image.channels;
  const OIIO::ImageBuf linear(
      OIIO::ImageSpec(image.width, image.height, image.channels, OIIO::TypeDesc::FLOAT),
      const_cast<float*>(image.pixels.data()));  // read only
  const OIIO::ImageBuf colors = IBA::colorconvert(
      IBA::clamp(IBA::mul(IBA::channels(linear, num_colors, {}), exposure), 0.f, 1.f), "linear",
      "sRGB", /*unpremult=*/false);
  if (colors.has_error() || !colors.initialized()) {
    *error = "cannot write " + path + ": cannot sRGB-encode: " + OiioError(colors.geterror());
    return false;
  }
  std::vector<float> encoded(size_t(image.width) * image.height * num_colors);
  colors.get_pixels(colors.roi(), OIIO::TypeDesc::FLOAT, encoded.data());
  std::vector<unsigned char> bytes(image.pixels.size());
  for (size_t p = 0; p < size_t(image.width) * image.height; ++p) {
    for (int c = 0; c < image.channels; ++c) {
      const size_t i = p * image.channels + c;
      bytes[i] = ToByte(c == alpha ? image.pixels[i] : encoded[p * num_colors + c]);
    }
  }
  return WriteAtomic(path, "png", spec, OIIO::TypeDesc::UINT8, bytes.data(), error);
}

bool WriteMaskPng(const std::string& path, const Image& mask, std::string* error) {
  if (!CheckImage(path, mask, error)) return false;
  if (mask.channels > 4) {
    *error = "cannot write " + path + ": PNG takes 1 to 4 channels, the mask has " +
             std::to_string(mask.channels);
    return false;
  }
  OIIO::ImageSpec spec(mask.width, mask.height, mask.channels, OIIO::TypeDesc::UINT8);
  NameChannels(&spec);
  spec.attribute("oiio:UnassociatedAlpha", 1);  // every channel as is
  std::vector<unsigned char> bytes(mask.pixels.size());
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = ToByte(mask.pixels[i]);
  return WriteAtomic(path, "png", spec, OIIO::TypeDesc::UINT8, bytes.data(), error);
}

float SrgbToLinear(float v) {
  // IEC 61966-2-1, evaluated in double so that the float result is correctly rounded.
  const double x = v;
  if (x <= 0.04045) return static_cast<float>(x / 12.92);
  return static_cast<float>(std::pow((x + 0.055) / 1.055, 2.4));
}

float LinearToSrgb(float v) {
  const double x = v;
  if (x <= 0.0031308) return static_cast<float>(x * 12.92);
  return static_cast<float>(1.055 * std::pow(x, 1.0 / 2.4) - 0.055);
}

}  // namespace ivory
