#include "solver/checkpoint.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "data/file_util.h"

namespace ivory {
namespace {

SolverState SomeState() {
  SolverState s;
  s.optimizer = "gauss_newton";
  s.stage = 1;
  s.iteration = 17;
  s.stage_iteration = 5;
  s.seconds = 12.25;
  s.u = {0.1, -1.0 / 3, 2.5};
  s.adam.iteration = 3;
  s.adam.m = {1e-3, 2e-3, -1e-300};
  s.adam.v = {1e-6, 4e-6, 0};
  s.adam.moments_since = 2;
  s.gauss_newton.iteration = 5;
  s.gauss_newton.information = std::vector<double>(9, 0.5);
  s.gauss_newton.information_at = {0.1, -0.3, 2.4};
  s.gauss_newton.averaged = 2;
  s.gauss_newton.average = {0.1, -0.3, 2.45};
  s.gauss_newton.estimated_iteration = 4;
  s.gauss_newton.estimates = 2;
  s.gauss_newton.trust = 0.25;
  s.gauss_newton.rejected = 3;
  s.gauss_newton.divergence.has_best = true;
  s.gauss_newton.divergence.best_loss = 7e-3;
  s.gauss_newton.divergence.best = {0.1, -0.3, 2.4};
  s.gauss_newton.divergence.recent = {8e-3, 9e-3};
  s.gauss_newton.divergence.reverts = 1;
  s.gauss_newton.divergence.damping = 0.5;
  return s;
}

std::string TextOf(const SolverState& s) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "ivory_checkpoint_test_state.json").string();
  std::string error, text;
  EXPECT_TRUE(WriteSolverState(path, s, &error)) << error;
  EXPECT_TRUE(ReadFile(path, &text, &error)) << error;
  std::remove(path.c_str());
  return text;
}

// Replaces the first `"key": old` in `text`.
std::string Replaced(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

TEST(CheckpointTest, SolverStateRoundTripsBitForBit) {
  const SolverState s = SomeState();
  SolverState back;
  std::string error;
  ASSERT_TRUE(ParseSolverState(TextOf(s), "state.json", &back, &error)) << error;
  EXPECT_EQ(back.optimizer, s.optimizer);
  EXPECT_EQ(back.stage, s.stage);
  EXPECT_EQ(back.iteration, s.iteration);
  EXPECT_EQ(back.stage_iteration, s.stage_iteration);
  EXPECT_EQ(back.seconds, s.seconds);
  EXPECT_EQ(back.u, s.u);
  EXPECT_EQ(back.adam.m, s.adam.m);
  EXPECT_EQ(back.adam.v, s.adam.v);
  EXPECT_EQ(back.adam.moments_since, s.adam.moments_since);
  EXPECT_EQ(back.gauss_newton.information, s.gauss_newton.information);
  EXPECT_EQ(back.gauss_newton.information_at, s.gauss_newton.information_at);
  EXPECT_EQ(back.gauss_newton.average, s.gauss_newton.average);
  EXPECT_EQ(back.gauss_newton.estimated_iteration, s.gauss_newton.estimated_iteration);
  EXPECT_EQ(back.gauss_newton.estimates, s.gauss_newton.estimates);
  EXPECT_EQ(back.gauss_newton.trust, s.gauss_newton.trust);
  EXPECT_EQ(back.gauss_newton.rejected, s.gauss_newton.rejected);
  EXPECT_EQ(back.gauss_newton.divergence.best, s.gauss_newton.divergence.best);
  EXPECT_EQ(back.gauss_newton.divergence.recent, s.gauss_newton.divergence.recent);
  EXPECT_EQ(back.gauss_newton.divergence.reverts, 1);
  EXPECT_EQ(back.gauss_newton.divergence.damping, 0.5);
}

// solver_files_fuzzer found `"iteration": 4.4e33`: nlohmann's get<int>() converts it with
// undefined behaviour (the sanitizer build reports it). Every integer must be refused, with its
// key, when it is not an integer in int's range.
TEST(CheckpointTest, RefusesIntegersThatAreNotIntsNamingTheKey) {
  const std::string good = TextOf(SomeState());
  const struct {
    std::string from, to, key;
  } cases[] = {
      {"\"stage\": 1", "\"stage\": 4.44444e+33", "stage"},
      {"\"iteration\": 17", "\"iteration\": 1e10", "iteration"},
      {"\"stage_iteration\": 5", "\"stage_iteration\": 2.5", "stage_iteration"},
      {"\"moments_since\": 2", "\"moments_since\": 3000000000", "moments_since"},
      {"\"estimates\": 2", "\"estimates\": -1e300", "estimates"},
      {"\"reverts\": 1", "\"reverts\": 18446744073709551615", "reverts"},
      {"\"rejected\": 3", "\"rejected\": \"3\"", "rejected"},
  };
  for (const auto& c : cases) {
    SolverState s;
    std::string error;
    EXPECT_FALSE(ParseSolverState(Replaced(good, c.from, c.to), "state.json", &s, &error)) << c.to;
    EXPECT_NE(error.find("state.json: " + c.key + ": expected an integer"), std::string::npos)
        << c.to << " -> " << error;
  }
}

TEST(CheckpointTest, RefusesOutOfRangeAndInconsistentStatesNamingTheGroup) {
  const std::string good = TextOf(SomeState());
  SolverState s;
  std::string error;
  EXPECT_FALSE(
      ParseSolverState(Replaced(good, "\"stage\": 1", "\"stage\": -1"), "state.json", &s, &error));
  EXPECT_EQ(error, "state.json: stage: out of range or inconsistent");
  EXPECT_FALSE(ParseSolverState(Replaced(good, "\"trust\": 0.25", "\"trust\": 2"), "state.json", &s,
                                &error));
  EXPECT_EQ(error, "state.json: gauss_newton: out of range or inconsistent");
  EXPECT_FALSE(ParseSolverState(good.substr(0, good.size() / 2), "state.json", &s, &error));
  EXPECT_EQ(error.rfind("state.json: not a valid solver state: ", 0), 0u) << error;
}

}  // namespace
}  // namespace ivory
