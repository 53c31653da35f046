// FitOptions' validation and the optimizer names (issue 15: the optimizer was a string compared
// in four places, an unknown name silently ran NCG; 17 range checks shared one message).
#include <gtest/gtest.h>

#include "solver/fit_session.h"

namespace ivory {
namespace {

FitOptions Valid() {
  FitOptions o;
  o.schedule = {{FitGroups(), 10}};
  o.out_dir = "/tmp/unused";
  return o;
}

TEST(FitOptionsTest, OptimizerNamesRoundTripAndUnknownNamesAreRefused) {
  for (Optimizer o : {Optimizer::kGaussNewton, Optimizer::kAdam, Optimizer::kLbfgs,
                      Optimizer::kNcg, Optimizer::kBfgs}) {
    Optimizer parsed = Optimizer::kAdam == o ? Optimizer::kBfgs : Optimizer::kAdam;
    std::string error;
    ASSERT_TRUE(ParseOptimizer(OptimizerName(o), &parsed, &error)) << error;
    EXPECT_EQ(parsed, o);
  }
  Optimizer parsed = Optimizer::kAdam;
  std::string error;
  EXPECT_FALSE(ParseOptimizer("newton", &parsed, &error));
  EXPECT_EQ(parsed, Optimizer::kAdam) << "left unchanged";
  EXPECT_EQ(error, "unknown optimizer 'newton': expected gauss_newton, adam, lbfgs, ncg, bfgs");
  EXPECT_STREQ(OptimizerName(FitOptions().optimizer), "gauss_newton") << "the default";
}

TEST(FitOptionsTest, IsValidNamesEveryViolatedConditionOnItsOwnLine) {
  std::string error;
  EXPECT_TRUE(Valid().IsValid(&error)) << error;
  FitOptions o = Valid();
  o.adam.learning_rate = 0;
  o.gauss_newton.step_fraction = 1.5;
  o.checkpoint_every = 0;
  o.hessian_spp = 0;
  ASSERT_FALSE(o.IsValid(&error));
  EXPECT_EQ(error,
            "adam.learning_rate > 0 (is 0)\n"
            "0 < gauss_newton.step_fraction <= 1 (is 1.5)\n"
            "hessian_spp >= 1 (is 0)\n"
            "checkpoint_every >= 1 (is 0)");
  FitOptions empty = Valid();
  empty.schedule.clear();
  empty.out_dir.clear();
  ASSERT_FALSE(empty.IsValid(&error));
  EXPECT_EQ(error, "schedule: no stage to run\nout_dir: empty");
}

// --staged: each stage adds groups to the previous one's, the phase (and the surface, gums and
// cavity) only in the last; stages that free nothing new are dropped. Before stop 25 the first
// stage, "enamel only", also freed the phase, gums and cavity albedo of --fit.
TEST(FitScheduleTest, PaperScheduleAddsThePhaseAndTheRestOnlyInTheLastStage) {
  FitGroups all;
  std::string error;
  ASSERT_TRUE(FitGroups::Parse("enamel,dentin,shape,surface,phase", &all, &error)) << error;
  std::vector<FitStage> stages = PaperSchedule(all, 10);
  ASSERT_EQ(stages.size(), 3u);
  EXPECT_EQ(stages[0].groups.ToString(), "enamel");
  EXPECT_EQ(stages[1].groups.ToString(), "enamel,dentin,shape");
  EXPECT_EQ(stages[2].groups.ToString(), "enamel,dentin,shape,surface,phase");
  EXPECT_EQ(stages[0].iterations, 4);
  EXPECT_EQ(stages[1].iterations, 3);
  EXPECT_EQ(stages[2].iterations, 3);

  // Without the rest, the last stage would repeat the second: two stages.
  stages = PaperSchedule(FitGroups(), 9);
  ASSERT_EQ(stages.size(), 2u);
  EXPECT_EQ(stages[0].groups.ToString(), "enamel");
  EXPECT_EQ(stages[1].groups.ToString(), "enamel,dentin,shape");
  EXPECT_EQ(stages[0].iterations + stages[1].iterations, 9);

  // No enamel: no empty first stage.
  FitGroups dentin;
  ASSERT_TRUE(FitGroups::Parse("dentin,phase", &dentin, &error)) << error;
  stages = PaperSchedule(dentin, 6);
  ASSERT_EQ(stages.size(), 2u);
  EXPECT_EQ(stages[0].groups.ToString(), "dentin");
  EXPECT_EQ(stages[1].groups.ToString(), "dentin,phase");
  EXPECT_EQ(stages[0].iterations, 3);
}

}  // namespace
}  // namespace ivory
