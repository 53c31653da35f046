// cycles_scenes: the scenes of the Cycles side-by-side (bench/cycles_compare.sh, issue 16).
//   cycles_scenes --out=DIR
// writes DIR/ball/scene.json (the scattering two-region ball: enamel σt 0.6-1.0 /mm,
// dentin 2.5-3.5 /mm, one HG lobe, thin dielectric boundary η = 1.631, 128x128, one point light)
// and DIR/incisor/scene.json (the synthetic incisor at its literature parameters with the
// phase as one lobe of the same mean cosine, one camera, one frontal light, the grey
// backdrop), meshes beside them; DIR/check/scene.json is the export's test scene (WriteCheck).
#include <gflags/gflags.h>

#include <cstdio>
#include <string>

#include "data/file_util.h"
#include "data/mesh.h"
#include "data/scene.h"
#include "data/synthetic_capture.h"
#include "tests/test_scenes.h"

DEFINE_string(out, "", "Output folder.");
DEFINE_int32(width, 128, "Image width of both scenes (the incisor's height is 3/4 of it).");

namespace ivory {
namespace {

bool WriteBall(const std::string& dir, std::string* error) {
  // Enamel and dentin share albedo and phase, so that the sigmoid blend (which Cycles cannot
  // carry) changes nothing and both renderers render one model exactly.
  Scene scene;
  scene.render.spp = 256;
  scene.render.max_depth = 64;
  const int w = FLAGS_width;
  scene.cameras.push_back(testing::LookAtCamera("front", {0, 0, 60}, w, w, 6.0 * w));
  PointLight light;
  light.name = "key";
  light.position = {30, 40, 60};
  light.intensity = Rgb::Constant(3000);
  scene.lights.push_back(light);
  const Medium enamel =
      testing::MakeMedium(Rgb(0.6, 0.8, 1.0), Rgb(0.97, 0.95, 0.93), 0.4, 0, /*beta=*/1);
  const Medium dentin =
      testing::MakeMedium(Rgb(2.5, 3.0, 3.5), Rgb(0.97, 0.95, 0.93), 0.4, 0, /*beta=*/1);
  Tooth tooth = testing::MakeSphereTooth(4, 2.2, enamel, dentin, /*subdivisions=*/4);
  tooth.name = "ball";
  tooth.enamel_mesh_file = "meshes/enamel.obj";
  tooth.dentin_mesh_file = "meshes/dentin.obj";
  tooth.surface.absorption = Rgb(0.95, 0.9, 0.85);
  scene.teeth.push_back(tooth);
  return MakeDirectories(dir + "/meshes", error) &&
         WriteObj(dir + "/" + tooth.enamel_mesh_file, tooth.enamel_mesh, error) &&
         WriteObj(dir + "/" + tooth.dentin_mesh_file, tooth.dentin_mesh, error) &&
         WriteScene(dir + "/scene.json", scene, error);
}

// The export's check (tests/blender_render_test.sh): the ball in front of a Lambertian
// backdrop, an off-centre principal point and non-square image, a chromatic key light and a
// second light between the ball and the backdrop (each photo is lit by its light alone).
bool WriteCheck(const std::string& dir, std::string* error) {
  if (!WriteBall(dir, error)) return false;
  Scene scene;
  SceneLoadOptions load;
  load.load_photos = false;
  if (!LoadScene(dir + "/scene.json", load, &scene, error)) return false;
  Camera& c = scene.cameras[0];
  c.height = c.width * 3 / 4;
  c.cx = 0.4 * c.width;
  c.cy = 0.6 * c.height;
  scene.lights[0].intensity = Rgb(3000, 2000, 1200);
  PointLight back = scene.lights[0];
  back.name = "back";
  back.position = {-7, 6, -9};  // between the ball and the backdrop: transillumination
  scene.lights.push_back(back);
  DiffuseObject backdrop;
  backdrop.name = "backdrop";
  backdrop.mesh_file = "meshes/backdrop.obj";
  backdrop.mesh = testing::MakeBox({-30, -30, -14}, {30, 30, -12});
  backdrop.albedo = Rgb(0.5, 0.6, 0.7);
  scene.diffuse.push_back(backdrop);
  return WriteObj(dir + "/" + backdrop.mesh_file, backdrop.mesh, error) &&
         WriteScene(dir + "/scene.json", scene, error);
}

bool WriteIncisor(const std::string& dir, std::string* error) {
  SyntheticCaptureOptions o;
  o.teeth = 1;
  o.cameras = 1;
  o.lights = 1;
  o.width = FLAGS_width;
  o.height = FLAGS_width * 3 / 4;
  o.spp = 256;
  Scene capture, truth;
  if (!BuildSyntheticCapture(o, &capture, &truth, error)) return false;
  // One HG lobe of the literature phase's mean cosine (Cycles renders one lobe per shader
  // exactly, two not as their mixture: data/blender_export.h), so that both render one phase.
  for (Medium* m : {&capture.teeth[0].enamel, &capture.teeth[0].dentin}) {
    m->phase.g1 = m->phase.beta * m->phase.g1 + (1 - m->phase.beta) * m->phase.g2;
    m->phase.beta = Rgb::Ones();
  }
  return WriteSyntheticCapture(dir, capture, truth, error);
}

int Run() {
  std::string error;
  if (FLAGS_out.empty()) {
    std::fprintf(stderr, "cycles_scenes: --out is required\n");
    return 2;
  }
  if (!WriteBall(FLAGS_out + "/ball", &error) || !WriteIncisor(FLAGS_out + "/incisor", &error) ||
      !WriteCheck(FLAGS_out + "/check", &error)) {
    std::fprintf(stderr, "cycles_scenes: %s\n", error.c_str());
    return 1;
  }
  std::printf("wrote %s/{ball,incisor,check}/scene.json\n", FLAGS_out.c_str());
  return 0;
}

}  // namespace
}  // namespace ivory

int main(int argc, char** argv) {
  gflags::SetUsageMessage("Writes the scenes of the Cycles side-by-side (bench/cycles_compare.sh).");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  return ivory::Run();
}
