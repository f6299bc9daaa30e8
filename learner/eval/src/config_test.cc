#include "lift/eval/config.h"

#include <unistd.h>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "lift/apt/intrinsic_reward.h"
#include "lift/common/files.h"
#include "lift/eval/tasks.h"
#include "lift/reward/captions.h"
#include "run_config.pb.h"

namespace lift::eval {
namespace {
namespace fs = std::filesystem;

fs::path SourceDir() {
  const char* s = std::getenv("LIFT_SOURCE_DIR");
  return s ? fs::path(s) : fs::path(".");
}

std::string Temp(const std::string& name, const std::string& text) {
  auto p = fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()) + ".textproto");
  std::ofstream(p) << text;
  return p.string();
}

TEST(ComposeTest, OverlayReplacesSetFieldsOnly) {
  const auto base = Temp("base",
                         "run_id: \"b\"\nworld { height: 32 max_steps: 50 setups: \"milk_cow\" setups: \"kill_cow\" }\n"
                         "learner { iterations: 7 }\n");
  const auto over = Temp("over", "world { max_steps: 80 setups: \"shear_sheep\" }\napt { enabled: true k: 3 }\n");
  auto cfg = ComposeConfig(base, over, {"learner.iterations=9"});
  EXPECT_EQ(cfg.run_id(), "b");
  EXPECT_EQ(cfg.world().height(), 32u);     // kept from base
  EXPECT_EQ(cfg.world().max_steps(), 80u);  // replaced
  ASSERT_EQ(cfg.world().setups_size(), 1);  // repeated: replaced as a whole
  EXPECT_EQ(cfg.world().setups(0), "shear_sheep");
  EXPECT_TRUE(cfg.apt().enabled());
  EXPECT_EQ(cfg.apt().k(), 3u);
  EXPECT_EQ(cfg.learner().iterations(), 9u);  // --set after the overlay
  // The composed text is a complete config that loads back to the same thing.
  lift::config::RunConfig back;
  ParseTextConfig("composed", ComposedConfigText(cfg, base, over, {}), {}, &back);
  EXPECT_EQ(back.SerializeAsString(), cfg.SerializeAsString());
  fs::remove(base);
  fs::remove(over);
}

TEST(ComposeTest, BadOverlayNamesFileAndLine) {
  const auto over = Temp("bad", "apt {\n  k: 3\n  nope: 1\n}\n");
  try {
    ComposeConfig("", over, {});
    FAIL() << "no throw";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(over + ":3"), std::string::npos) << e.what();
  }
  fs::remove(over);
}

TEST(EvalConfigTest, Validates) {
  lift::config::RunConfig cfg;
  ValidateEvalConfig(cfg);
  cfg.mutable_eval()->set_episodes(0);
  EXPECT_THROW(ValidateEvalConfig(cfg), ConfigError);
  cfg.mutable_eval()->set_episodes(20);
  cfg.mutable_eval()->add_tasks("bake_cake");
  EXPECT_THROW(ValidateEvalConfig(cfg), ConfigError);
}

// Every method preset parses, overlays every base config in deploy/configs
// and passes this component's checks.
TEST(MethodPresetsTest, EveryPresetParsesAndComposes) {
  const fs::path methods = SourceDir() / "deploy" / "configs" / "methods";
  std::vector<std::string> bases{""};
  for (const auto& e : fs::directory_iterator(SourceDir() / "deploy" / "configs")) {
    if (e.path().extension() == ".textproto") bases.push_back(e.path().string());
  }
  for (const auto& m : MethodNames()) {
    const auto path = methods / (m + ".textproto");
    ASSERT_TRUE(fs::exists(path)) << path;
    EXPECT_FALSE(PaperLabel(m).empty());
    for (const auto& base : bases) {
      SCOPED_TRACE(m + " over " + (base.empty() ? "<defaults>" : base));
      lift::config::RunConfig cfg;
      ASSERT_NO_THROW(cfg = ComposeConfig(base, path.string(), {}));
      EXPECT_NO_THROW(ValidateEvalConfig(cfg));
      EXPECT_NO_THROW(lift::apt::ValidateAptConfig(cfg));
      const bool apt = m == "apt" || m == "apt_vlm";
      EXPECT_EQ(cfg.apt().enabled(), apt);
      if (m == "apt") {
        EXPECT_EQ(cfg.apt().representation(), "vae");
      }
      if (m == "apt_vlm") {
        EXPECT_EQ(cfg.apt().representation(), "vlm");
      }
      if (m == "lift_oracle") {
        EXPECT_EQ(cfg.proposer().backend(), "file");
      }
      if (m == "lift_no_stabilization") {
        EXPECT_FALSE(cfg.reward().stabilization().enabled());
      }
      if (m == "lift_no_prior") {
        EXPECT_TRUE(cfg.learner().policy().no_prior());
      }
      if (m == "lift_softmax") {
        EXPECT_NE(cfg.reward().score(), lift::config::SCORE_LOGIT);
      }
      if (m == "lift") {
        EXPECT_TRUE(cfg.reward().stabilization().enabled());
        EXPECT_FALSE(cfg.learner().policy().no_prior());
        EXPECT_EQ(cfg.reward().score(), lift::config::SCORE_LOGIT);
      }
    }
  }
  EXPECT_THROW(PaperLabel("nope"), std::invalid_argument);
}

// lift_oracle trains on exactly the evaluation instructions.
TEST(MethodPresetsTest, OracleTasksAreTheHumanInstructions) {
  auto text = lift::ReadFile((SourceDir() / "deploy/configs/methods/oracle_tasks.csv").string());
  ASSERT_TRUE(text.ok());
  auto map = ParseInstructionsCsv(*text, "oracle_tasks.csv");
  ASSERT_EQ(map.size(), 8u);
  for (const auto& t : DefaultTasks()) EXPECT_EQ(map[t.name], t.instruction) << t.name;
}

// The shipped rewordings (lift-eval --instructions) give every task other
// words than the paper's. The second set also repeats none of the video-text
// model's paraphrases, training or held-out, so nothing was fitted to it.
TEST(MethodPresetsTest, RewordedInstructionSetsGiveEveryTaskOtherWords) {
  auto lower = [](std::string s) {
    for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
  };
  std::set<std::string> paraphrases;
  for (int cls = 0; cls < lift::reward::kNumCaptionClasses; ++cls) {
    for (const auto& p : lift::reward::TrainParaphrases(cls)) paraphrases.insert(lower(p));
  }
  for (int cls = 0; cls < lift::world::kNumSetups; ++cls) {
    for (const auto& p : lift::reward::HeldOutParaphrases(cls)) paraphrases.insert(lower(p));
  }
  for (const std::string file : {"reworded_instructions.csv", "reworded_instructions_2.csv"}) {
    auto text = lift::ReadFile((SourceDir() / "deploy/configs" / file).string());
    ASSERT_TRUE(text.ok()) << file;
    const auto map = ParseInstructionsCsv(*text, file);
    ASSERT_EQ(map.size(), 8u) << file;
    for (const auto& t : DefaultTasks()) {
      ASSERT_EQ(map.count(t.name), 1u) << file << ": " << t.name;
      EXPECT_NE(lower(map.at(t.name)), lower(t.instruction)) << file << ": " << t.name;
      if (file == "reworded_instructions_2.csv") {
        EXPECT_EQ(paraphrases.count(lower(map.at(t.name))), 0u) << file << ": " << map.at(t.name);
      }
    }
  }
}

}  // namespace
}  // namespace lift::eval
