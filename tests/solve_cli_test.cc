// ivory_solve as a program: bad input exits 2 with a message, --dump_gradient, checkpoints that
// resume bit for bit, and SIGTERM mid-solve leaving a valid fit.json.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "data/file_util.h"
#include "data/scene.h"
#include "tests/test_util.h"

namespace ivory {
namespace {

const std::string kBin = IVORY_BINARY_DIR;
const std::string kSolve = kBin + "/solver/ivory_solve";
const std::string kSynth = kBin + "/data/ivory_synth";

// A tiny capture: one camera, three lights, 24x18 pixels, coarse meshes.
class SolveCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("solve-cli");
    const CommandResult r =
        RunCommand(kSynth + " --out=" + dir_->path() +
                   "/capture --cameras=1 --lights=3 --width=24 --height=18 --spp=4 "
                   "--tooth_rings=16 --tooth_segments=16 --max_depth=8");
    ASSERT_EQ(r.status, 0) << r.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string Scene() { return dir_->path() + "/capture/scene.json"; }
  static std::string Common() {
    return " --scene=" + Scene() + " --spp=1 --max_depth=4 --progress=false --compare=false";
  }
  static TempDir* dir_;
};
TempDir* SolveCliTest::dir_ = nullptr;

TEST_F(SolveCliTest, BadInputExitsTwoWithAMessage) {
  const std::string out = " --out=" + dir_->path() + "/bad";
  struct Case {
    std::string args, expect;
  } cases[] = {
      {"", "--scene is required"},
      {" --scene=" + dir_->path() + "/missing.json" + out, "missing.json"},
      {Common() + out + " --optimizer=newton", "--optimizer=newton"},
      {Common() + out + " --holdout=light:L99", "light:L99"},
      {Common() + out + " --holdout=nonsense", "nonsense"},
      {Common() + out + " --fit=enamel,teeth", "teeth"},
      {Common() + out + " --downsample=0", "--downsample"},
      {Common() + out + " --optimizer=gauss_newton --gn_step=0", "--gn_step"},
      {Common() + out + " --gn_max_step=-1", "--gn_max_step"},
      {Common() + out + " --gn_hold_below_z=-1", "--gn_hold_below_z"},
      {Common() + out + " --jacobian_spp=0", "--jacobian_spp >= 1"},
      {Common() + " --dump_gradient=" + dir_->path() + "/g.json", "--iterations=0"},
      {Common() + out + " --report=false --report_standard_errors", "--report_standard_errors"},
  };
  for (const Case& c : cases) {
    const CommandResult r = RunCommand(kSolve + c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.args << "\n" << r.output;
  }
  // A scene file with a typo in a key: the loader's message reaches the user.
  std::string text, error;
  ASSERT_TRUE(ReadFile(Scene(), &text, &error));
  const size_t at = text.find("\"albedo\"");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 8, "\"albdo\"");
  const std::string typo = dir_->path() + "/capture/typo.json";
  ASSERT_TRUE(WriteFileAtomic(typo, text, &error));
  const CommandResult r = RunCommand(kSolve + " --scene=" + typo + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("albdo"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir_->path() + "/bad/fit.json"));
}

TEST_F(SolveCliTest, DumpGradientWritesLossAndNestedGradient) {
  const std::string path = dir_->path() + "/gradient.json";
  const CommandResult r = RunCommand(kSolve + Common() + " --iterations=0 --dump_gradient=" + path);
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_GT(j.at("loss").get<double>(), 0);
  const auto& tooth = j.at("gradient").at("teeth").at(0);
  EXPECT_EQ(tooth.at("name"), "11");
  double norm = 0;
  for (const char* key : {"sigma_t", "albedo"}) {
    for (double g : tooth.at("enamel").at(key).get<std::vector<double>>()) {
      EXPECT_TRUE(std::isfinite(g));
      norm += std::abs(g);
    }
  }
  EXPECT_GT(norm, 0);
  EXPECT_EQ(tooth.at("enamel").at("phase").at("g1").size(), 3u);
  EXPECT_EQ(tooth.at("dentin_weights").size(), 3u);
}

int Count(const std::string& text, const std::string& needle) {
  int n = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

// report.html after a solve: one row per free scalar of the stdout table, each photo marked
// fitted or held out, the standard errors filled in with --report_standard_errors (and written
// to standard_errors.json); none with --report=false. (tests/report_browser_test.sh opens the
// page in a browser.)
TEST_F(SolveCliTest, ReportHasEveryPhotoAndFreeParameter) {
  ivory::Scene scene;
  std::string error;
  SceneLoadOptions options;
  options.load_photos = false;
  ASSERT_TRUE(LoadScene(Scene(), options, &scene, &error)) << error;
  const std::string held = scene.images.back().light;
  const std::string out = dir_->path() + "/report";
  const std::string args = Common() +
                           " --optimizer=adam --iterations=2 --fit=enamel --holdout=light:" + held +
                           " --out=" + out;
  CommandResult r = RunCommand(kSolve + args + " --report_standard_errors --jacobian_spp=2");
  ASSERT_EQ(r.status, 0) << r.output;
  const size_t table = r.output.find("fit report: ");
  ASSERT_NE(table, std::string::npos) << r.output;
  int free = 0;
  ASSERT_EQ(std::sscanf(r.output.c_str() + table, "fit report: %d", &free), 1) << r.output;
  EXPECT_NE(r.output.find(", standard_errors.json, report.html\n"), std::string::npos) << r.output;
  std::string html;
  ASSERT_TRUE(ReadFile(out + "/report.html", &html, &error)) << error;
  EXPECT_EQ(Count(html, "<tr class=\"param\""), free);
  EXPECT_EQ(Count(html, "data-role=\"held-out\""), 1);
  EXPECT_EQ(Count(html, "data-role=\"fitted\""), static_cast<int>(scene.images.size()) - 1);
  EXPECT_EQ(Count(html, "<td class=\"number se\">"), free);
  EXPECT_EQ(Count(html, "<td class=\"number se\">\xe2\x80\x94</td>"), 0)
      << "a free scalar without a standard error:\n"
      << html;
  std::ifstream in(out + "/standard_errors.json");
  EXPECT_EQ(nlohmann::json::parse(in).at("parameters").size(), static_cast<size_t>(free));

  const std::string quiet = dir_->path() + "/no_report";
  r = RunCommand(kSolve + Common() +
                 " --optimizer=adam --iterations=1 --report=false --out=" + quiet);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_FALSE(std::filesystem::exists(quiet + "/report.html"));
  EXPECT_EQ(r.output.find("report.html"), std::string::npos) << r.output;
}

std::vector<double> StateU(const std::string& dir) {
  std::ifstream in(dir + "/solver_state.json");
  return nlohmann::json::parse(in).at("u").get<std::vector<double>>();
}

TEST_F(SolveCliTest, ResumeContinuesBitForBit) {
  const std::string a = dir_->path() + "/straight", b = dir_->path() + "/split";
  // Extending a finished run continues from the point it returned; with iterate averaging
  // that is the tail's mean, not the last iterate, so the straight run differs by design.
  // (Resuming an interrupted run inside the tail is bit for bit: minimizers_test.cc.)
  const std::string args =
      Common() + " --optimizer=adam --minibatch=2 --checkpoint_every=2 --average_tail=0";
  CommandResult r = RunCommand(kSolve + args + " --out=" + a + " --iterations=6");
  ASSERT_EQ(r.status, 0) << r.output;
  r = RunCommand(kSolve + args + " --out=" + b + " --iterations=3");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(StateU(a), StateU(b));
  r = RunCommand(kSolve + args + " --out=" + b + " --iterations=6 --resume");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(StateU(a), StateU(b));
  // The resumed log has one row per iteration, as the straight one.
  auto rows = [](const std::string& dir) {
    std::ifstream in(dir + "/convergence.csv");
    int n = 0;
    for (std::string line; std::getline(in, line);) ++n;
    return n;
  };
  EXPECT_EQ(rows(a), rows(b));
  // Resuming with another optimizer is refused.
  r = RunCommand(kSolve + Common() + " --optimizer=lbfgs --out=" + b + " --iterations=8 --resume");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("adam"), std::string::npos) << r.output;
}

// Gauss–Newton keeps its matrix in solver_state.json: a resumed run does not re-estimate it
// (that would draw other Jacobian samples) and continues bit for bit.
TEST_F(SolveCliTest, GaussNewtonResumeContinuesBitForBit) {
  const std::string a = dir_->path() + "/gn_straight", b = dir_->path() + "/gn_split";
  const std::string args = Common() +
                           " --optimizer=gauss_newton --hessian_spp=2 --checkpoint_every=2 "
                           "--average_tail=0 --fit=enamel";
  // Matrix estimates a run logged: the resumed stage must add none that the straight run did not
  // make (it restores H from the state; the minimizer's own re-estimates happen in both).
  auto estimates = [](const std::string& log) {
    int n = 0;
    for (size_t p = log.find("Gauss-Newton matrix"); p != std::string::npos;
         p = log.find("Gauss-Newton matrix", p + 1)) {
      ++n;
    }
    return n;
  };
  const CommandResult straight = RunCommand(kSolve + args + " --out=" + a + " --iterations=6");
  ASSERT_EQ(straight.status, 0) << straight.output;
  const CommandResult first = RunCommand(kSolve + args + " --out=" + b + " --iterations=3");
  ASSERT_EQ(first.status, 0) << first.output;
  EXPECT_NE(StateU(a), StateU(b));
  const CommandResult resumed =
      RunCommand(kSolve + args + " --out=" + b + " --iterations=6 --resume");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_EQ(estimates(first.output) + estimates(resumed.output), estimates(straight.output))
      << "the resumed stage re-estimated H:\n"
      << resumed.output;
  EXPECT_EQ(StateU(a), StateU(b));
  std::ifstream in(b + "/solver_state.json");
  const nlohmann::json state = nlohmann::json::parse(in);
  EXPECT_EQ(state.at("gauss_newton").at("information").size(), 36u);  // 6 enamel scalars
}

// --gn_hold_below_z: off by default (not even a negative z holds a scalar); above every z it
// holds every scalar at the scene's value.
TEST_F(SolveCliTest, GaussNewtonHoldsTheScalarsBelowTheInformationThreshold) {
  const std::string args = Common() + " --optimizer=gauss_newton --hessian_spp=2 --iterations=2";
  CommandResult r = RunCommand(
      kSolve + args + " --fit=enamel,dentin,shape,surface --out=" + dir_->path() + "/gn_hold_none");
  ASSERT_EQ(r.status, 0) << r.output;
  const size_t z = r.output.find("information z per scalar:");
  ASSERT_NE(z, std::string::npos) << r.output;
  ASSERT_NE(r.output.substr(z, r.output.find('\n', z) - z).find(" -"), std::string::npos)
      << "the case needs a scalar with a negative z estimate:\n"
      << r.output;
  EXPECT_EQ(r.output.find(" held:"), std::string::npos) << r.output;
  const std::string all = dir_->path() + "/gn_hold_all";
  r = RunCommand(kSolve + args + " --fit=enamel --gn_hold_below_z=1e30 --out=" + all);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("6 scalar(s) with z < 1e+30 held:"), std::string::npos) << r.output;
  std::ifstream scene_in(Scene()), fit_in(all + "/fit.json");
  const nlohmann::json scene = nlohmann::json::parse(scene_in), fit = nlohmann::json::parse(fit_in);
  const nlohmann::json& start = scene.at("teeth")[0].at("enamel");
  for (const char* key : {"sigma_t", "albedo"}) {
    for (int c = 0; c < 3; ++c) {
      const double x = start.at(key)[c].get<double>();
      EXPECT_NEAR(fit.at("teeth")[0].at("enamel").at(key)[c].get<double>(), x, 1e-12 * x)
          << key << "[" << c << "]";
    }
  }
}

TEST_F(SolveCliTest, SigtermLeavesAValidFit) {
  const std::string out = dir_->path() + "/terminated";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string scene = "--scene=" + Scene();
    const std::string dir = "--out=" + out;
    execl(kSolve.c_str(), kSolve.c_str(), scene.c_str(), dir.c_str(), "--iterations=100000",
          "--spp=1", "--max_depth=4", "--checkpoint_every=1", "--progress=false",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!std::filesystem::exists(out + "/solver_state.json") &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(std::filesystem::exists(out + "/solver_state.json"));
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  ivory::Scene fit;
  std::string error;
  SceneLoadOptions options;
  options.load_photos = false;
  EXPECT_TRUE(LoadScene(out + "/fit.json", options, &fit, &error)) << error;
  // Nothing half-written is left behind.
  for (const auto& entry : std::filesystem::directory_iterator(out)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path();
  }
}

}  // namespace
}  // namespace ivory
