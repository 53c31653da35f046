// ivory_prepare --assemble (issue 18 part 5): the assembled scene loads and equals its inputs
// (cameras, lights, photos and masks matched to the right pair, teeth rebased); each bad input
// exits 2 naming the file and the value, writing nothing; and a capture written out as a real
// rig gives it (real_capture_writer) comes back through the camera import and the photo
// preparation within the 8-bit sRGB step.
#include "prepare/scene_assembly.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "data/file_util.h"
#include "data/image.h"
#include "data/json_reader.h"
#include "data/scene.h"
#include "data/synthetic_capture.h"
#include "prepare/photo_radiometry.h"
#include "prepare/real_capture_writer.h"
#include "tests/test_util.h"

namespace ivory {
namespace {

namespace fs = std::filesystem;

const std::string kPrepare = std::string(IVORY_BINARY_DIR) + "/prepare/ivory_prepare";

// A distinct smooth pattern per photo (index k), in (0.002, 0.9): a swap of two photos shows.
Image Pattern(int width, int height, int k) {
  Image im(width, height, 3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      for (int c = 0; c < 3; ++c) {
        const double t = (x + 0.37 * y * (c + 1) + 3.1 * k) / (width + height);
        im.at(x, y, c) = static_cast<float>(0.002 + 0.898 * (0.5 + 0.5 * std::sin(6.0 * t + c)));
      }
    }
  }
  return im;
}

double MaxDifference(const Image& a, const Image& b) {
  double d = 0;
  for (size_t i = 0; i < a.pixels.size() && a.pixels.size() == b.pixels.size(); ++i) {
    d = std::max(d, double(std::abs(a.pixels[i] - b.pixels[i])));
  }
  return a.pixels.size() == b.pixels.size() ? d : 1e30;
}

// A tiny synthetic capture (one incisor, cameras center and left, lights L00 and L01, 16x12)
// with pattern photos instead of renders, and cameras.json / lights.json beside it.
class SceneAssemblyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SyntheticCaptureOptions o;
    o.cameras = 2;
    o.lights = 2;
    o.width = 16;
    o.height = 12;
    o.tooth_rings = 12;
    o.tooth_segments = 12;
    std::string error;
    ASSERT_TRUE(BuildSyntheticCapture(o, &capture_, &truth_, &error)) << error;
    ASSERT_TRUE(WriteSyntheticCapture(synth_, capture_, truth_, &error)) << error;
    for (size_t i = 0; i < capture_.images.size(); ++i) {
      const Photo& p = capture_.images[i];
      ASSERT_TRUE(WriteExr(synth_ + "/" + p.file, Pattern(16, 12, int(i)), &error)) << error;
    }
    const Json scene = Json::parse(SceneToJson(capture_));
    ASSERT_TRUE(WriteFileAtomic(dir_ / "cameras.json", Json({{"cameras", scene["cameras"]}}).dump(),
                                &error));
    ASSERT_TRUE(
        WriteFileAtomic(dir_ / "lights.json", Json({{"lights", scene["lights"]}}).dump(), &error));
    ASSERT_TRUE(MakeDirectories(dir_ / "prepared", &error));
  }
  // The photo of pair i as the photo preparation names it.
  std::string Linear(int i) const {
    const Photo& p = capture_.images[i];
    return dir_ / ("prepared/" + p.camera + "_" + p.light + "_linear.exr");
  }
  void WriteLinear(int i) const {
    std::string error;
    ASSERT_TRUE(WriteExr(Linear(i), Pattern(16, 12, i), &error)) << error;
  }
  SceneAssemblyOptions Options(const std::string& out) const {
    SceneAssemblyOptions o;
    o.cameras = dir_ / "cameras.json";
    o.lights = dir_ / "lights.json";
    o.teeth = {synth_ + "/scene.json"};
    o.diffuse = {synth_ + "/scene.json"};
    o.out_dir = out;
    return o;
  }
  TempDir dir_{"scene-assembly"};
  std::string synth_ = dir_ / "synth";
  Scene capture_, truth_;
};

TEST_F(SceneAssemblyTest, AssembledSceneLoadsAndEqualsItsInputs) {
  ASSERT_EQ(capture_.images.size(), 4u);  // center:L00, center:L01, left:L00, left:L01
  for (int i = 0; i < 4; ++i) WriteLinear(i);
  // One photo's own valid mask (what --photos writes): pixel (3, 4) invalid; with the camera's
  // mask the scene must get their AND.
  Image valid(16, 12, 1);
  std::fill(valid.pixels.begin(), valid.pixels.end(), 1.f);
  valid.at(3, 4, 0) = 0.f;
  std::string error;
  const Photo& first = capture_.images[0];
  const std::string valid_png =
      dir_ / ("prepared/" + first.camera + "_" + first.light + "_valid.png");
  ASSERT_TRUE(WriteMaskPng(valid_png, valid, &error));
  SceneAssemblyOptions o = Options(dir_ / "out");
  for (int i = 3; i >= 0; --i) o.photos.push_back(Linear(i));  // order must not matter
  o.masks = {synth_ + "/masks/center.png", synth_ + "/masks/left.png", valid_png};
  SceneAssemblyReport report;
  bool bad_input = false;
  ASSERT_TRUE(AssembleScene(o, &report, &error, &bad_input)) << error;

  // What is on disk, read by the scene loader, equals the inputs.
  Scene s;
  ASSERT_TRUE(LoadScene(dir_ / "out/scene.json", SceneLoadOptions(), &s, &error)) << error;
  ASSERT_EQ(s.cameras.size(), capture_.cameras.size());
  for (size_t c = 0; c < s.cameras.size(); ++c) {
    EXPECT_EQ(s.cameras[c].name, capture_.cameras[c].name);
    EXPECT_EQ(s.cameras[c].fx, capture_.cameras[c].fx);
    EXPECT_EQ(s.cameras[c].cy, capture_.cameras[c].cy);
    EXPECT_EQ(s.cameras[c].world_to_camera, capture_.cameras[c].world_to_camera);
  }
  ASSERT_EQ(s.lights.size(), 2u);
  EXPECT_EQ(s.lights[1].position, capture_.lights[1].position);
  EXPECT_TRUE((s.lights[1].intensity == capture_.lights[1].intensity).all());
  ASSERT_EQ(s.teeth.size(), 1u);
  EXPECT_EQ(s.teeth[0].enamel_mesh_file, "../synth/meshes/11_enamel.obj");
  EXPECT_EQ(s.teeth[0].enamel_mesh.num_triangles(), capture_.teeth[0].enamel_mesh.num_triangles());
  ASSERT_EQ(s.diffuse.size(), 1u);
  EXPECT_EQ(s.diffuse[0].mesh_file, "../synth/meshes/backdrop.obj");
  ASSERT_EQ(s.images.size(), 4u);
  Image camera_mask;
  ASSERT_TRUE(ReadImageRaw(synth_ + "/masks/center.png", &camera_mask, &error));
  for (int i = 0; i < 4; ++i) {
    const Photo& want = capture_.images[i];
    const Photo* got = nullptr;
    for (const Photo& p : s.images) {
      if (p.camera == want.camera && p.light == want.light) got = &p;
    }
    ASSERT_NE(got, nullptr) << want.camera << ":" << want.light;
    EXPECT_EQ(got->file, "../prepared/" + want.camera + "_" + want.light + "_linear.exr");
    EXPECT_EQ(MaxDifference(got->image, Pattern(16, 12, i)), 0) << got->file;
    // A swapped pair would be caught: the neighbour's pattern differs.
    EXPECT_GT(MaxDifference(got->image, Pattern(16, 12, (i + 1) % 4)), 0.01);
    ASSERT_FALSE(got->mask.pixels.empty());
    if (i == 0) {
      EXPECT_EQ(got->mask_file, "masks/" + want.camera + "_" + want.light + ".png");
      for (int y = 0; y < 12; ++y) {
        for (int x = 0; x < 16; ++x) {
          const bool expected = camera_mask.at(x, y, 0) != 0.f && !(x == 3 && y == 4);
          EXPECT_EQ(got->mask.at(x, y, 0) != 0.f, expected) << x << "," << y;
        }
      }
    } else {
      EXPECT_EQ(got->mask_file, "../synth/masks/" + want.camera + ".png");
    }
  }
  EXPECT_EQ(report.combined_masks, 1);

  // Explicit pairs override the names: swapping two is taken as told, and the content check
  // above would see it.
  SceneAssemblyOptions swapped = Options(dir_ / "swapped");
  const Photo& a = capture_.images[0];
  const Photo& b = capture_.images[1];
  swapped.photo_pairs = {a.camera + ":" + a.light + ":" + Linear(1),
                         b.camera + ":" + b.light + ":" + Linear(0)};
  ASSERT_TRUE(AssembleScene(swapped, &report, &error, &bad_input)) << error;
  ASSERT_EQ(report.scene.images.size(), 2u);
  EXPECT_EQ(report.scene.images[0].camera + ":" + report.scene.images[0].light,
            a.camera + ":" + a.light);
  EXPECT_EQ(MaxDifference(report.scene.images[0].image, Pattern(16, 12, 1)), 0);
  EXPECT_GT(MaxDifference(report.scene.images[0].image, Pattern(16, 12, 0)), 0.01);
}

TEST_F(SceneAssemblyTest, BadInputExitsTwoNamingTheFileAndValueWritingNothing) {
  for (int i = 0; i < 4; ++i) WriteLinear(i);
  std::string error;
  ASSERT_TRUE(MakeDirectories(dir_ / "other", &error));
  ASSERT_TRUE(WriteExr(dir_ / "other/top_L00.exr", Pattern(16, 12, 0), &error));
  ASSERT_TRUE(WriteExr(dir_ / "other/center_L09.exr", Pattern(16, 12, 0), &error));
  ASSERT_TRUE(WriteExr(dir_ / "other/left_L01.exr", Pattern(15, 12, 0), &error));
  ASSERT_TRUE(WriteExr(dir_ / "other/center_L00.exr", Pattern(16, 12, 0), &error));
  ASSERT_TRUE(WriteMaskPng(dir_ / "other/right.png", Image(16, 12, 1), &error));
  ASSERT_TRUE(WriteMaskPng(dir_ / "other/center_small.png", Image(8, 12, 1), &error));
  const std::string base = kPrepare + " --assemble --cameras=" + dir_ / "cameras.json" +
                           " --lights=" + dir_ / "lights.json" + " --teeth=" + synth_ +
                           "/scene.json --out=" + dir_ / "out";
  const std::string good = Linear(0) + "," + Linear(1);
  struct Case {
    std::string args, file, value;
  } cases[] = {
      // A photo without a camera.
      {" --photos=" + dir_ / "other/top_L00.exr", "top_L00.exr", "no CAMERA_LIGHT pair"},
      // A light lights.json lacks.
      {" --photos=" + dir_ / "other/center_L09.exr", "center_L09.exr", "light \"L09\" is not in"},
      {" --photo_pairs=center:L07:" + Linear(0), "lights.json", "light \"L07\""},
      {" --photo_pairs=top:L00:" + Linear(0), "cameras.json", "camera \"top\""},
      // A size mismatch, naming the camera's size.
      {" --photos=" + dir_ / "other/left_L01.exr", "left_L01.exr", "is 15x12"},
      {" --photos=" + good + " --masks=" + dir_ / "other/center_small.png", "center_small.png",
       "names no photo"},
      // A duplicate camera:light pair.
      {" --photos=" + good + "," + dir_ / "other/center_L00.exr", "other/center_L00.exr",
       "center:L00 has two photos"},
      // A mask for no photo given.
      {" --photos=" + good + " --masks=" + dir_ / "other/right.png", "right.png", "names no photo"},
      {" --photos=" + good + " --photo_pairs=center:L00:" + Linear(0), "--photo_pairs",
       "exactly one of"},
      {" --photo_pairs=center:L00", "center:L00", "expected camera:light:file"},
      {" --photos=" + dir_ / "other/missing_*.exr", "missing_*.exr", "matches no file"},
  };
  for (const Case& c : cases) {
    const CommandResult r = RunCommand(base + c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.file), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.value), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(dir_ / "out")) << c.args;
  }
  // The size message names the camera's calibrated size too.
  const CommandResult r = RunCommand(base + " --photos=" + dir_ / "other/left_L01.exr");
  EXPECT_NE(r.output.find("camera \"left\""), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("width = 16, height = 12"), std::string::npos) << r.output;
  // And the good input passes through the same command line.
  const CommandResult ok = RunCommand(base + " --photos=" + good);
  EXPECT_EQ(ok.status, 0) << ok.output;
  EXPECT_TRUE(fs::exists(dir_ / "out/scene.json"));
}

// |Decode(code) - x| for the 8-bit sRGB code nearest to Encode(x): at most the half step there.
double HalfStep(double x) {
  const double s = LinearToSrgb(static_cast<float>(x));
  const double up = SrgbToLinear(static_cast<float>(std::min(1.0, s + 0.5 / 255))) - x;
  const double down = x - SrgbToLinear(static_cast<float>(std::max(0.0, s - 0.5 / 255)));
  return std::max(up, down) + 1e-6;  // float rounding of the curve
}

TEST_F(SceneAssemblyTest, RealCaptureRoundTripsWithinTheEightBitStep) {
  // Two pixels too bright for the camera: clipped, so they must come back invalid.
  std::string error;
  for (const Photo& p : capture_.images) {
    Image im = Pattern(16, 12, 0);
    ReadImage(synth_ + "/" + p.file, &im, &error);
    im.at(5, 5, 0) = im.at(6, 7, 2) = 1.6f;
    ASSERT_TRUE(WriteExr(synth_ + "/" + p.file, im, &error)) << error;
  }
  for (const std::string format : {"png", "jpg"}) {
    RealCaptureOptions o;
    o.format = format;
    const std::string real = dir_ / ("real_" + format);
    RealCaptureReport report;
    ASSERT_TRUE(WriteRealCapture(synth_ + "/scene.json", real, o, &report, &error)) << error;
    EXPECT_EQ(report.photos, 4);
    EXPECT_EQ(report.clipped_values, 4 * 2);

    // The OpenCV calibration files come back as the synth's cameras (the -0.5 pixel-centre
    // shift undone by the import).
    const CommandResult cams =
        RunCommand(kPrepare + " --opencv_calibration=" + real + "/calibration/center.yml," + real +
                   "/calibration/left.yml --out=" + real + "/prepared");
    ASSERT_EQ(cams.status, 0) << cams.output;
    Json cameras;
    ASSERT_TRUE(
        ParseJsonText(Slurp(real + "/prepared/cameras.json"), "cameras.json", &cameras, &error));
    cameras["format"] = "ivory.scene/1";
    Scene imported;
    ASSERT_TRUE(ParseScene(cameras.dump(), "cameras.json", real, {false, false}, &imported, &error))
        << error;
    ASSERT_EQ(imported.cameras.size(), 2u);
    for (int c = 0; c < 2; ++c) {
      EXPECT_NEAR(imported.cameras[c].cx, capture_.cameras[c].cx, 1e-9);
      EXPECT_NEAR(imported.cameras[c].cy, capture_.cameras[c].cy, 1e-9);
      EXPECT_NEAR(imported.cameras[c].fx, capture_.cameras[c].fx, 1e-9);
      EXPECT_LT((imported.cameras[c].world_to_camera - capture_.cameras[c].world_to_camera)
                    .cwiseAbs()
                    .maxCoeff(),
                1e-9);
    }

    // The photos through the black frame and the chart.
    std::vector<std::string> photos;
    for (const Photo& p : capture_.images) {
      photos.push_back(real + "/photos/" + p.camera + "_" + p.light + "." + format);
    }
    PhotoPreparationOptions po;
    po.black_frame = real + "/black_frame." + format;
    po.color_chart = real + "/color_chart.csv";
    po.out_dir = real + "/linear";
    PhotoPreparationReport prepared;
    ASSERT_TRUE(PreparePhotos(photos, po, &prepared, &error)) << error;
    ASSERT_TRUE(prepared.has_matrix);
    // The chart undoes the exposure and white balance: M = diag(1 / (exposure gain)) to the
    // chart's own 8-bit rounding.
    const Eigen::Vector3d gain = o.exposure * o.white_balance;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(prepared.matrix(r, c), r == c ? 1 / gain[r] : 0, 0.01 / gain[r]);
      }
    }
    const Eigen::Matrix3d residual =
        prepared.matrix * gain.asDiagonal().toDenseMatrix() - Eigen::Matrix3d::Identity();
    // The bound: half the 8-bit step at each channel's exposed value, through M, plus M's own
    // error times the value (PNG: lossless, so this is all). JPEG at quality 100 without chroma
    // subsampling still rounds its DCT coefficients and its YCbCr values: allowed 5 codes
    // (10 half steps; measured up to about 3.6 codes on this pattern of 8x8-block-scale detail).
    const double steps = format == "png" ? 1.0 : 10.0;
    double worst_ratio = 0;
    int invalid = 0;
    for (size_t i = 0; i < capture_.images.size(); ++i) {
      Image original, linear, valid;
      ASSERT_TRUE(ReadImage(synth_ + "/" + capture_.images[i].file, &original, &error));
      ASSERT_TRUE(ReadImage(prepared.photos[i].linear_exr, &linear, &error)) << error;
      ASSERT_TRUE(ReadImageRaw(prepared.photos[i].valid_png, &valid, &error)) << error;
      for (int y = 0; y < 12; ++y) {
        for (int x = 0; x < 16; ++x) {
          const bool clipped = (x == 5 && y == 5) || (x == 6 && y == 7);
          EXPECT_EQ(valid.at(x, y, 0) == 0.f, clipped) << format << " " << x << "," << y;
          if (clipped) {
            ++invalid;
            continue;
          }
          Eigen::Vector3d v, q;
          for (int c = 0; c < 3; ++c) {
            v[c] = original.at(x, y, c);
            q[c] = steps * HalfStep(gain[c] * v[c] + report.black_level);
          }
          const Eigen::Vector3d bound = prepared.matrix.cwiseAbs() * q + (residual * v).cwiseAbs();
          for (int c = 0; c < 3; ++c) {
            const double d = std::abs(linear.at(x, y, c) - v[c]);
            EXPECT_LE(d, bound[c])
                << format << " photo " << i << " pixel " << x << "," << y << " channel " << c
                << ": " << linear.at(x, y, c) << " vs " << v[c];
            worst_ratio = std::max(worst_ratio, d / bound[c]);
          }
        }
      }
    }
    EXPECT_EQ(invalid, 8);
    // The bound is not loose by orders: the worst pixel uses a good part of it.
    EXPECT_GT(worst_ratio, 0.2) << format;
    std::printf("%s: worst |prepared - original| / bound = %.3f (%g half steps)\n", format.c_str(),
                worst_ratio, steps);
  }
}

}  // namespace
}  // namespace ivory
