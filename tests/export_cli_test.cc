// ivory_export's command line: both formats write their files; bad input exits 2, names what is
// wrong and writes nothing.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/test_util.h"

namespace ivory {
namespace {

const std::string kBin = IVORY_BINARY_DIR;
const std::string kExport = kBin + "/data/ivory_export";
const std::string kSynth = kBin + "/data/ivory_synth";


class ExportCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const CommandResult r = RunCommand(kSynth + " --out=" + dir_.path() +
                                "/capture --cameras=1 --lights=1 --width=16 --height=12 "
                                "--tooth_rings=12 --tooth_segments=12 --photos=false");
    ASSERT_EQ(r.status, 0) << r.output;
  }
  std::string Scene() const { return dir_.path() + "/capture/scene.json"; }
  TempDir dir_{"export-cli"};
};

TEST_F(ExportCliTest, WritesBothFormats) {
  CommandResult r = RunCommand(kExport + " --scene=" + Scene() + " --format=blender --out=" +
                        dir_.path() + "/b");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string script = Slurp(dir_.path() + "/b/scene_cycles.py");
  EXPECT_NE(script.find("SCENE = __import__('json').loads("), std::string::npos);
  EXPECT_NE(script.find("# Approximation: "), std::string::npos);  // the literature media
  r = RunCommand(kExport + " --scene=" + Scene() + " --format=gltf --out=" + dir_.path() + "/g");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_GT(std::filesystem::file_size(dir_.path() + "/g/scene.bin"), 0u);
  EXPECT_NE(Slurp(dir_.path() + "/g/scene.gltf").find("KHR_materials_volume"), std::string::npos);
}

TEST_F(ExportCliTest, BadInputExitsTwoNamingItAndWritesNothing) {
  struct Case {
    std::string args, named;
  } cases[] = {
      {" --scene=" + Scene() + " --format=obj", "--format=obj"},
      {" --scene=" + dir_.path() + "/missing.json --format=gltf", "missing.json"},
      {" --format=gltf", "--scene"},
      {" --scene=" + Scene() + " --threads=-1", "--threads=-1"},
  };
  for (const Case& c : cases) {
    const std::string out = dir_.path() + "/bad";
    const CommandResult r = RunCommand(kExport + c.args + " --out=" + out);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.named), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_FALSE(std::filesystem::exists(out)) << c.args;
  }
}

}  // namespace
}  // namespace ivory
