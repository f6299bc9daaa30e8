#include "lift/dds/checks.h"

#include <gtest/gtest.h>

#include <limits>

#include "probe_samples.h"

namespace lift::dds {
namespace {

using probe::Fill;
using probe::SampleSpec;
using probe::SampleStorage;

SampleSpec Spec() {
  SampleSpec spec;
  spec.run_id = "r";
  spec.size = 20 * 8 * 8 * 3;
  spec.height = 8;
  spec.width = 8;
  spec.context_frames = 15;
  return spec;
}

TEST(Checks, ValidTrajectoryPasses) {
  SampleStorage st;
  lift_msgs_Trajectory t;
  Fill(Spec(), &st, &t);
  EXPECT_EQ(t.num_steps, 5u);
  EXPECT_TRUE(CheckTrajectory(t, "r", 23).ok());
  EXPECT_TRUE(CheckTrajectory(t, "", 0).ok());
}

TEST(Checks, FramesOrActionsOfTheWrongLengthAreBadSize) {
  SampleStorage st;
  lift_msgs_Trajectory t;
  SampleSpec spec = Spec();
  spec.corrupt = "frames";
  Fill(spec, &st, &t);
  Status s = CheckTrajectory(t, "r");
  EXPECT_TRUE(s.IsInvalidArgument());
  EXPECT_EQ(DropReason(s), "bad_size");
  EXPECT_NE(s.message().find("frames length"), std::string::npos) << s.message();
  spec.corrupt = "actions";
  Fill(spec, &st, &t);
  s = CheckTrajectory(t, "r");
  EXPECT_EQ(DropReason(s), "bad_size");
  EXPECT_NE(s.message().find("actions length"), std::string::npos) << s.message();
}

TEST(Checks, BadValuesAndWrongRun) {
  SampleStorage st;
  lift_msgs_Trajectory t;
  Fill(Spec(), &st, &t);
  EXPECT_EQ(DropReason(CheckTrajectory(t, "other")), "wrong_run");
  EXPECT_EQ(DropReason(CheckTrajectory(t, "r", 2)), "bad_value");  // actions go up to 22
  st.f1[0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(DropReason(CheckTrajectory(t, "r")), "bad_value");
  Fill(Spec(), &st, &t);
  st.flags[0] = lift_msgs_kStepTerminal;  // episode end before the last step
  EXPECT_EQ(DropReason(CheckTrajectory(t, "r")), "bad_value");
  Fill(Spec(), &st, &t);
  t.num_steps = 0;
  EXPECT_EQ(DropReason(CheckTrajectory(t, "r")), "bad_size");
  // A non-finite bootstrap value once passed here and ended the run in PPO.
  for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    Fill(Spec(), &st, &t);
    t.bootstrap_value = bad;
    const Status s = CheckTrajectory(t, "r");
    EXPECT_EQ(DropReason(s), "bad_value");
    EXPECT_NE(s.message().find("bootstrap_value"), std::string::npos) << s.message();
  }
}

TEST(Checks, RewardAndEmbedding) {
  SampleStorage st;
  lift_msgs_Reward r;
  SampleSpec spec = Spec();
  spec.size = 64;
  Fill(spec, &st, &r);
  EXPECT_TRUE(CheckReward(r, "r").ok());
  st.f1[3] = std::numeric_limits<float>::infinity();
  EXPECT_EQ(DropReason(CheckReward(r, "r")), "bad_value");
  lift_msgs_TaskEmbedding e;
  Fill(spec, &st, &e);
  EXPECT_TRUE(CheckTaskEmbedding(e, "r").ok());
  st.f1[0] *= 2;
  EXPECT_EQ(DropReason(CheckTaskEmbedding(e, "r")), "bad_value");  // not normalized
  EXPECT_EQ(DropReason(CheckTaskEmbedding(e, "x")), "wrong_run");
}

// Every poison kind lift-dds-probe can inject fails the arrival check of its
// topic (Weights and Model poison is for the blob decoder, tensor_blob_test).
TEST(Checks, EveryProbePoisonKindIsDropped) {
  for (const std::string& kind : probe::PoisonKinds("trajectory")) {
    SampleStorage st;
    lift_msgs_Trajectory t;
    SampleSpec spec = Spec();
    spec.corrupt = kind;
    Fill(spec, &st, &t);
    const Status s = CheckTrajectory(t, "r", 23);
    EXPECT_FALSE(s.ok()) << kind;
    EXPECT_TRUE(DropReason(s) == "bad_size" || DropReason(s) == "bad_value") << kind << ": " << s.message();
  }
  for (const std::string& kind : probe::PoisonKinds("reward")) {
    SampleStorage st;
    lift_msgs_Reward r;
    SampleSpec spec = Spec();
    spec.size = 64;
    spec.corrupt = kind;
    Fill(spec, &st, &r);
    EXPECT_EQ(DropReason(CheckReward(r, "r")), "bad_value") << kind;
  }
  for (const std::string& kind : probe::PoisonKinds("task_embedding")) {
    SampleStorage st;
    lift_msgs_TaskEmbedding e;
    SampleSpec spec = Spec();
    spec.size = 64;
    spec.corrupt = kind;
    Fill(spec, &st, &e);
    EXPECT_EQ(DropReason(CheckTaskEmbedding(e, "r")), "bad_value") << kind;
  }
}

TEST(Checks, FiniteButHugeOrImpossibleNumbersAreBadValue) {
  SampleStorage st;
  lift_msgs_Trajectory t;
  Fill(Spec(), &st, &t);
  ASSERT_TRUE(CheckTrajectory(t, "r").ok());
  t.bootstrap_value = 1e30f;  // squares to infinity in the value loss
  EXPECT_EQ(DropReason(CheckTrajectory(t, "r")), "bad_value");
  Fill(Spec(), &st, &t);
  st.f1[2] = 0.7f;  // log pi(a) > 0: a probability above 1
  EXPECT_EQ(DropReason(CheckTrajectory(t, "r")), "bad_value");
  Fill(Spec(), &st, &t);
  st.f2[1] = -2e6f;
  EXPECT_EQ(DropReason(CheckTrajectory(t, "r")), "bad_value");
  lift_msgs_Reward r;
  SampleSpec spec = Spec();
  spec.size = 64;
  Fill(spec, &st, &r);
  st.f1[0] = 100.f;  // the largest a logit-scaled cosine gets: fine
  EXPECT_TRUE(CheckReward(r, "r").ok());
  st.f1[0] = -1e5f;
  EXPECT_EQ(DropReason(CheckReward(r, "r")), "bad_value");
}

}  // namespace
}  // namespace lift::dds
