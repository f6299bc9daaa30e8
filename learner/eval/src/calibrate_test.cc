#include "lift/eval/calibrate.h"

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lift/common/image_io.h"
#include "lift/policy/policy.h"
#include "lift/reward/video_text_model.h"
#include "lift/world/setup.h"
#include "run_config.pb.h"

namespace lift::eval {
namespace {
namespace fs = std::filesystem;

std::vector<std::string> Split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::stringstream in(line);
  for (std::string cell; std::getline(in, cell, sep);) out.push_back(cell);
  if (!line.empty() && line.back() == sep) out.emplace_back();
  return out;
}

// A whole calibration on untrained models, small enough for a unit test:
// 32x32 worlds, 24-step episodes, 2 prior rollouts and 1 scripted episode
// of each kind per setup.
class CalibrateTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("lift_calibrate_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    cfg_.mutable_world()->set_height(32);
    cfg_.mutable_world()->set_width(32);
    cfg_.mutable_world()->set_max_steps(24);
    cfg_.mutable_world()->set_training_seed(1);
    auto* arch = cfg_.mutable_reward()->mutable_architecture();
    arch->set_frame_height(32);
    arch->set_frame_width(32);
    arch->set_base_channels(4);
    arch->set_frame_features(16);
    arch->set_embed_dim(16);
    arch->set_text_buckets(512);
    arch->set_text_dim(16);
    arch->set_ff_dim(16);
    cfg_.mutable_reward()->set_window(8);
    arch->set_temporal_frames(4);
    lift::reward::TinyClip model(*arch, 8, 3);
    const std::string model_path = (dir_ / "vlm.pt").string();
    lift::reward::SaveTinyClip(model, model_path);
    cfg_.mutable_reward()->set_model_path(model_path);

    lift::config::PolicyConfig pc;
    pc.set_height(32);
    pc.set_width(32);
    pc.set_hidden(32);
    pc.set_layers(1);
    pc.set_heads(2);
    pc.set_context(4);
    pc.set_instruction_dim(16);
    pc.set_cnn_width(4);
    lift::policy::PolicyNet prior(pc);
    options_.prior_path = (dir_ / "prior.blob").string();
    lift::policy::SavePolicy(prior, options_.prior_path);
    options_.prior_episodes_per_setup = 2;
    options_.scripted_episodes_per_setup = 1;
    options_.parallel_envs = 4;
    options_.out_dir = (dir_ / "out").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
  lift::config::RunConfig cfg_;
  CalibrationRunOptions options_;
};

TEST_F(CalibrateTest, EpisodesCsvSaysWhatHappenedInEachEpisode) {
  const CalibrationRun run = RunCalibration(cfg_, options_);
  std::ifstream in(options_.out_dir + "/episodes.csv");
  std::string header;
  ASSERT_TRUE(std::getline(in, header));
  EXPECT_EQ(header,
            "task,source,success,max_trailing_mean,stabilized_return,first_success_step,max_step,hits,hurts,events");
  size_t rows = 0;
  for (std::string line; std::getline(in, line); ++rows) {
    const auto cells = Split(line, ',');
    ASSERT_EQ(cells.size(), 10u) << line;
    const bool success = cells[2] == "1";
    const int first_success = std::stoi(cells[5]);
    const int max_step = std::stoi(cells[6]);
    // The simulator's first success step is given exactly for successes.
    EXPECT_EQ(success, first_success >= 0) << line;
    EXPECT_GE(max_step, 1) << line;
    EXPECT_LE(max_step, 24) << line;
    EXPECT_GE(std::stoi(cells[7]), 0);
    EXPECT_GE(std::stoi(cells[8]), 0);
    // Outcome events are "kind:object@step", space separated.
    for (const std::string& ev : Split(cells[9], ' ')) {
      if (ev.empty()) continue;
      EXPECT_NE(ev.find(':'), std::string::npos) << ev;
      EXPECT_NE(ev.find('@'), std::string::npos) << ev;
    }
  }
  EXPECT_EQ(rows, run.episodes.size());
  EXPECT_EQ(rows, 8u * (2 + 3));
  // No disagreement files unless asked for.
  EXPECT_FALSE(fs::exists(options_.out_dir + "/disagreements"));
}

TEST_F(CalibrateTest, WritesAGifAndAFrameSheetPerDisagreement) {
  options_.disagreements_per_task = 1;
  const CalibrationRun run = RunCalibration(cfg_, options_);
  // Which prior rollouts disagree at the chosen values, from the CSV.
  std::ifstream in(options_.out_dir + "/episodes.csv");
  std::string line;
  std::getline(in, line);
  std::vector<int> expected(8, 0);
  for (int i = 0; std::getline(in, line); ++i) {
    const auto cells = Split(line, ',');
    if (cells[1] != "prior") continue;
    const bool earned = std::stod(cells[4]) > 0;
    const bool success = cells[2] == "1";
    const int t = run.episodes[size_t(i)].task;
    if (earned != success) expected[size_t(t)] = 1;  // capped at 1 per task
  }
  int gifs = 0, pngs = 0, want = 0;
  for (int v : expected) want += v;
  // The untrained model pays some failures (the episodes are deterministic).
  ASSERT_GT(want, 0);
  {
    for (const auto& entry : fs::directory_iterator(options_.out_dir + "/disagreements")) {
      const std::string name = entry.path().filename().string();
      if (entry.path().extension() == ".gif") {
        ++gifs;
        EXPECT_GT(fs::file_size(entry.path()), 100u);
      }
      if (entry.path().extension() == ".png") {
        ++pngs;
        int h = 0, w = 0;
        lift::image::ReadPng(entry.path().string(), &h, &w);
        EXPECT_EQ(h, 4 * 32 * 2);  // 4 rows of 24 frames, each 2x
        EXPECT_EQ(w, 6 * 32 * 2);
        const bool named = name.find("_rewarded_failure_step") != std::string::npos ||
                           name.find("_missed_success_step") != std::string::npos;
        EXPECT_TRUE(named) << name;
      }
    }
  }
  EXPECT_EQ(gifs, want);
  EXPECT_EQ(pngs, want);
}

TEST_F(CalibrateTest, ScoresCsvHoldsEveryStepAgainstEveryInstruction) {
  options_.write_scores = true;
  const CalibrationRun run = RunCalibration(cfg_, options_);
  std::ifstream in(options_.out_dir + "/scores.csv");
  std::string header;
  ASSERT_TRUE(std::getline(in, header));
  const auto columns = Split(header, ',');
  ASSERT_EQ(columns.size(), 5u + 8u) << header;
  EXPECT_EQ(columns[0], "episode");
  EXPECT_EQ(columns[5], "logit_" + lift::world::SetupNames()[0]);
  size_t rows = 0, expected_rows = 0;
  for (const auto& e : run.episodes) expected_rows += e.raw.size();
  for (std::string line; std::getline(in, line); ++rows) {
    const auto cells = Split(line, ',');
    ASSERT_EQ(cells.size(), columns.size()) << line;
    const auto& e = run.episodes.at(std::stoul(cells[0]));
    EXPECT_EQ(cells[1], lift::world::SetupNames()[size_t(e.task)]);
    EXPECT_EQ(cells[2], e.source);
    EXPECT_EQ(cells[3], e.success ? "1" : "0");
    // With the logit score, the own instruction's column is the raw score.
    const size_t step = std::stoul(cells[4]);
    ASSERT_LT(step, e.raw.size());
    EXPECT_NEAR(std::stod(cells[5 + size_t(e.task)]), e.raw[step], 1e-4 * (1 + std::abs(e.raw[step]))) << line;
  }
  EXPECT_EQ(rows, expected_rows);
}

TEST_F(CalibrateTest, NoScoresCsvUnlessAskedFor) {
  RunCalibration(cfg_, options_);
  EXPECT_TRUE(fs::exists(options_.out_dir + "/episodes.csv"));
  EXPECT_FALSE(fs::exists(options_.out_dir + "/scores.csv"));
}

}  // namespace
}  // namespace lift::eval
