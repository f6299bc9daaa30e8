#include "lift/reward/clip_data.h"

#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "lift/reward/captions.h"
#include "lift/reward/vlm_tools.h"
#include "run_config.pb.h"

namespace lift::reward {
namespace {

using lift::world::Event;

TEST(Captions, EventsToClasses) {
  EXPECT_EQ(EventCaption({3, "use", "bucket", "cow"}), kCaptionMilkCow);
  EXPECT_EQ(EventCaption({3, "use", "bucket", "water"}), kCaptionFillWater);
  EXPECT_EQ(EventCaption({3, "kill", "diamond_sword", "zombie"}), kCaptionKillZombie);
  EXPECT_EQ(EventCaption({3, "kill", "hand", "chicken"}), kCaptionHuntChicken);
  EXPECT_EQ(EventCaption({3, "collect", "hand", "log"}), kCaptionCollectLogs);
  EXPECT_EQ(EventCaption({3, "hit", "diamond_sword", "cow"}), kNoCaption);  // a near miss
  for (int c = 0; c < kNumCaptionClasses; ++c) EXPECT_GE(TrainParaphrases(c).size(), 20u) << c;
  // Held-out paraphrases are never training wordings.
  for (int c = 0; c < lift::world::kNumSetups; ++c) {
    for (const auto& p : HeldOutParaphrases(c)) {
      for (int k = 0; k < kNumCaptionClasses; ++k) {
        for (const auto& t : TrainParaphrases(k)) EXPECT_NE(p, t);
      }
    }
  }
}

// Composed rewordings: many per class, no duplicates, never a held-out
// paraphrase (the report's held-out R@1 stays held out), and they include
// both shapes (a frame around a training paraphrase, the target named
// first).
TEST(Captions, ComposedParaphrasesAreManyDistinctAndNeverHeldOut) {
  for (int c = 0; c < kNumCaptionClasses; ++c) {
    const auto& composed = ComposedParaphrases(c);
    EXPECT_GE(composed.size(), 200u) << c;
    EXPECT_EQ(std::set<std::string>(composed.begin(), composed.end()).size(), composed.size()) << c;
    if (c < lift::world::kNumSetups) {
      for (const auto& h : HeldOutParaphrases(c)) {
        EXPECT_EQ(std::count(composed.begin(), composed.end(), h), 0) << h;
      }
    }
  }
  const auto& spider = ComposedParaphrases(kCaptionKillSpider);
  EXPECT_NE(std::find(spider.begin(), spider.end(), "try to kill a spider"), spider.end());
  EXPECT_NE(std::find(spider.begin(), spider.end(), "spot a spider and slay it"), spider.end());
  EXPECT_THROW(ComposedParaphrases(kNumCaptionClasses), std::out_of_range);
}

TEST(ClipData, LabelsFollowTheEventLog) {
  EpisodeData e;
  e.kind = lift::world::AgentKind::kDemo;
  e.num_frames = 30;
  e.events = {{10, "hit", "diamond_sword", "cow"}, {20, "kill", "diamond_sword", "cow"}};
  std::vector<Clip> clips;
  LabelEpisode(e, 0, kPositiveFrames, &clips);
  std::map<int, int> label;
  for (const auto& c : clips) label[c.end_frame] = c.label;
  EXPECT_EQ(label.at(19), kNoCaption);       // before the kill shows
  EXPECT_EQ(label.at(20), kCaptionKillCow);  // frames[20] is after step 20
  EXPECT_EQ(label.at(20 + kPositiveFrames - 1), kCaptionKillCow);
  EXPECT_EQ(label.count(20 + kPositiveFrames), 0u);  // ambiguous: skipped
  EXPECT_EQ(label.at(10), kNoCaption);               // a hit is not a kill
  // reward.training.positive_frames: every window that holds the event frame.
  clips.clear();
  LabelEpisode(e, 0, 10, &clips);
  label.clear();
  for (const auto& c : clips) label[c.end_frame] = c.label;
  EXPECT_EQ(label.at(29), kCaptionKillCow);
  EXPECT_EQ(label.at(19), kNoCaption);
}

TEST(ClipData, PriorRolloutsAreLabelledByTheirEventsWithHardNegatives) {
  EpisodeData e;
  e.kind = lift::world::AgentKind::kPlay;
  e.prior = true;
  e.num_frames = 40;
  e.events = {{25, "collect", "hand", "log"}};
  std::vector<Clip> clips;
  LabelEpisode(e, 0, kPositiveFrames, &clips);
  int positives = 0;
  for (const auto& c : clips) {
    if (c.end_frame < 25) {
      EXPECT_EQ(c.label, kNoCaption) << c.end_frame;
      EXPECT_TRUE(c.hard) << c.end_frame;  // the prior's near-misses and wandering
    } else {
      EXPECT_EQ(c.label, kCaptionCollectLogs) << c.end_frame;
      ++positives;
    }
  }
  EXPECT_EQ(positives, kPositiveFrames);
  // The same episode from scripted play: its negatives are not hard.
  e.prior = false;
  clips.clear();
  LabelEpisode(e, 0, kPositiveFrames, &clips);
  for (const auto& c : clips) EXPECT_FALSE(c.hard) << c.end_frame;
}

TEST(ClipData, PriorRolloutsNeedThePrior) {
  DataOptions o;
  o.world_seeds = {TrainingDataSeeds(1, 7, kReportSeedRng)[0]};
  o.setups = {lift::world::Setup::kKillCow};
  o.demo_episodes = o.near_miss_episodes = o.play_episodes = o.cross_task_episodes = 0;
  o.prior_episodes = 1;
  EXPECT_THROW(BuildClipDataset(o), std::invalid_argument);
  o.prior_path = "/nonexistent/prior.blob";
  EXPECT_THROW(BuildClipDataset(o), std::runtime_error);
}

TEST(VlmFingerprint, CoversThePriorOnlyWhenTrainingOnItsRollouts) {
  lift::config::RunConfig cfg;
  const std::string scripted = VlmFingerprint(cfg);
  // Without prior rollouts the prior's recipe does not define the model.
  lift::config::RunConfig other_prior = cfg;
  other_prior.mutable_learner()->mutable_prior()->set_episodes(cfg.learner().prior().episodes() + 1);
  EXPECT_EQ(VlmFingerprint(other_prior), scripted);
  // With them it does, and the rollouts' count and length define it too.
  cfg.mutable_reward()->mutable_training()->set_prior_episodes(3);
  other_prior.mutable_reward()->mutable_training()->set_prior_episodes(3);
  const std::string with_prior = VlmFingerprint(cfg);
  EXPECT_NE(with_prior, scripted);
  EXPECT_NE(VlmFingerprint(other_prior), with_prior);
  lift::config::RunConfig longer = cfg;
  longer.mutable_reward()->mutable_training()->set_prior_max_episode_steps(300);
  EXPECT_NE(VlmFingerprint(longer), with_prior);
  // Fields TrainVlm never reads leave it alone.
  lift::config::RunConfig stabilized = cfg;
  stabilized.mutable_reward()->mutable_stabilization()->set_b(1.5);
  stabilized.mutable_learner()->set_prior_path("/elsewhere/prior.blob");
  EXPECT_EQ(VlmFingerprint(stabilized), with_prior);
  EXPECT_EQ(with_prior.size(), 16u);
  // Oversampling the prior's positives changes the weights, so the key;
  // left at 0 it is spelled out nowhere (the shipped keys hold).
  lift::config::RunConfig oversampled = cfg;
  oversampled.mutable_reward()->mutable_training()->set_prior_positive_fraction(0.5);
  EXPECT_NE(VlmFingerprint(oversampled), with_prior);
  oversampled.mutable_reward()->mutable_training()->set_prior_positive_fraction(0);
  EXPECT_EQ(VlmFingerprint(oversampled), with_prior);
  // So do close demonstrations.
  lift::config::RunConfig close = cfg;
  close.mutable_reward()->mutable_training()->set_close_demo_episodes(2);
  EXPECT_NE(VlmFingerprint(close), with_prior);
  close.mutable_reward()->mutable_training()->set_close_demo_episodes(0);
  EXPECT_EQ(VlmFingerprint(close), with_prior);
  close.mutable_reward()->mutable_training()->set_close_near_miss_episodes(1);
  EXPECT_NE(VlmFingerprint(close), with_prior);
}

TEST(ClipData, SeedsAvoidTheReportSeeds) {
  const auto train = TrainingDataSeeds(30, 7, kReportSeedRng);
  ASSERT_EQ(train.size(), 30u);
  const auto eval = lift::world::EvaluationWorldSeeds(64, kReportSeedRng);
  for (uint32_t s : train) EXPECT_EQ(std::count(eval.begin(), eval.end(), s), 0) << s;
  EXPECT_EQ(train, TrainingDataSeeds(30, 7, kReportSeedRng));  // deterministic
}

// One training world seed of one setup, `demos` demonstrations and
// `near_misses` near misses, nothing else.
DataOptions OneSetup(lift::world::Setup setup, int demos, int near_misses) {
  DataOptions o;
  o.world_seeds = {TrainingDataSeeds(1, 7, kReportSeedRng)[0]};
  o.setups = {setup};
  o.demo_episodes = demos;
  o.near_miss_episodes = near_misses;
  o.play_episodes = 0;
  o.cross_task_episodes = 0;
  return o;
}

TEST(ClipData, WorldEpisodesGiveLabelledClips) {
  DataOptions o = OneSetup(lift::world::Setup::kKillCow, 1, 1);
  o.max_steps = 120;
  const ClipDataset d = BuildClipDataset(o);
  ASSERT_EQ(d.episodes.size(), 2u);
  EXPECT_GT(d.negatives.size(), 0u);
  EXPECT_GT(d.hard_negatives.size(), 0u);
  // Frames of a clip come from its episode, clamped at frame 0.
  const auto frames = GatherClipFrames(d, {0}, {0, 15});
  EXPECT_EQ(frames.size(0), 2);
  EXPECT_EQ(std::memcmp(frames[0].data_ptr<uint8_t>(), d.episodes[0].Frame(0), d.FrameBytes()), 0);
  if (d.episodes[0].success) {
    EXPECT_GT(d.positives_by_class[kCaptionKillCow].size(), 0u);
  }
}

// Close demonstrations come on top of the watchful ones, which keep their
// episodes frame for frame; they are episodes of their own and succeed.
TEST(ClipData, CloseDemonstrationsAreAddedBesideTheWatchfulOnes) {
  DataOptions o = OneSetup(lift::world::Setup::kKillZombie, 1, 0);
  const ClipDataset watchful = BuildClipDataset(o);
  o.close_demo_episodes = 1;
  const ClipDataset both = BuildClipDataset(o);
  ASSERT_EQ(watchful.episodes.size(), 1u);
  ASSERT_EQ(both.episodes.size(), 2u);
  EXPECT_EQ(both.episodes[0].frames, watchful.episodes[0].frames);
  EXPECT_NE(both.episodes[1].frames, watchful.episodes[0].frames);
  EXPECT_TRUE(both.episodes[1].success);
  EXPECT_GT(both.positives_by_class[kCaptionKillZombie].size(), watchful.positives_by_class[kCaptionKillZombie].size());
}

TEST(Instructions, CsvParsing) {
  const std::string path = "/tmp/lift_vlm_csv_" + std::to_string(getpid());
  {
    std::ofstream f(path);
    f << "task,instruction\n# comment\nmilk_cow, milk entities\nkill_zombie,\"slay zombie, now\"\n";
  }
  const auto rows = ReadInstructionsCsv(path);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0], (std::pair<int, std::string>{0, "milk entities"}));
  EXPECT_EQ(rows[1], (std::pair<int, std::string>{7, "slay zombie, now"}));
  {
    std::ofstream f(path);
    f << "milk_goat,milk a goat\n";
  }
  EXPECT_THROW(ReadInstructionsCsv(path), std::invalid_argument);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace lift::reward
