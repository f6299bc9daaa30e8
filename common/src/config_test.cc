#include "lift/common/config.h"

#include <gtest/gtest.h>

#include "lift/common/cli.h"
#include "run_config.pb.h"

namespace lift {
namespace {

using config::RunConfig;

ConfigError ParseError(const std::string& text, const std::vector<std::string>& overrides = {}) {
  RunConfig cfg;
  try {
    ConfigSource source = ParseTextConfig("run.textproto", text, overrides, &cfg);
    ValidateRunConfigCommon(cfg, source);
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no ConfigError for:\n" << text;
  return ConfigError("", "");
}

TEST(Config, ParsesAndRecordsLinesOfNestedFields) {
  RunConfig cfg;
  const ConfigSource source = ParseTextConfig(
      "run.textproto", "# comment\nrun_id: \"exp1\"\ndds {\n  domain: 3\n}\nreward_shards: 2\n", {}, &cfg);
  EXPECT_EQ(cfg.run_id(), "exp1");
  EXPECT_EQ(cfg.dds().domain(), 3u);
  EXPECT_EQ(cfg.reward_shards(), 2u);
  EXPECT_EQ(cfg.num_actors(), 2u);  // default
  EXPECT_EQ(source.Where("run_id"), "run.textproto:2");
  EXPECT_EQ(source.Where("dds.domain"), "run.textproto:4");
  EXPECT_EQ(source.Where("reward_shards"), "run.textproto:6");
  EXPECT_EQ(source.Where("num_actors"), "num_actors (default)");
}

TEST(Config, UnknownFieldNamesFileLineAndField) {
  const ConfigError e = ParseError("run_id: \"a\"\n\nnot_a_field: 1\n");
  EXPECT_EQ(e.where(), "run.textproto:3");
  EXPECT_NE(e.reason().find("not_a_field"), std::string::npos) << e.what();
}

TEST(Config, BadValueNamesFileLine) {
  const ConfigError e = ParseError("run_id: \"a\"\nreward_shards: -4\n");
  EXPECT_EQ(e.where(), "run.textproto:2");
  const ConfigError s = ParseError("dds {\n  domain: \"zero\"\n}\n");
  EXPECT_EQ(s.where(), "run.textproto:2");
}

TEST(Config, SyntaxErrorNamesFileLine) {
  const ConfigError e = ParseError("run_id: \"a\"\ndds {\n  domain: 1\n");
  EXPECT_EQ(e.where().rfind("run.textproto:", 0), 0u) << e.what();
}

TEST(Config, SemanticCheckPointsAtTheLine) {
  const ConfigError e = ParseError("run_id: \"a\"\nreward_shards: 0\n");
  EXPECT_EQ(e.where(), "run.textproto:2");
  EXPECT_NE(e.reason().find("reward_shards"), std::string::npos);
  const ConfigError id = ParseError("run_id: \"has space\"\n");
  EXPECT_EQ(id.where(), "run.textproto:1");
}

TEST(Config, SetOverridesFileAndIsNamedInErrors) {
  RunConfig cfg;
  const ConfigSource source =
      ParseTextConfig("run.textproto", "reward_shards: 2\n",
                      {"reward_shards=3", "run_id=bare-string", "dds.startup_deadline_s=1.5"}, &cfg);
  EXPECT_EQ(cfg.reward_shards(), 3u);
  EXPECT_EQ(cfg.run_id(), "bare-string");
  EXPECT_DOUBLE_EQ(cfg.dds().startup_deadline_s(), 1.5);
  EXPECT_EQ(source.Where("reward_shards"), "--set reward_shards=3");
  const ConfigError e = ParseError("", {"reward_shards=0"});
  EXPECT_EQ(e.where(), "--set reward_shards=0");
}

TEST(Config, BadSetIsAConfigError) {
  EXPECT_EQ(ParseError("", {"no_equals_sign"}).where(), "--set no_equals_sign");
  const ConfigError unknown = ParseError("", {"dds.nope=1"});
  EXPECT_NE(unknown.reason().find("nope"), std::string::npos);
  const ConfigError bad = ParseError("", {"dds.domain=abc"});
  EXPECT_NE(bad.reason().find("abc"), std::string::npos);
  EXPECT_NE(ParseError("", {"run_id.x=1"}).reason().find("not a nested message"), std::string::npos);
}

TEST(Config, MissingFileIsAConfigError) {
  RunConfig cfg;
  EXPECT_THROW(LoadTextConfig("/nonexistent/run.textproto", {}, &cfg), ConfigError);
}

TEST(Config, ListFieldsShowsDefaults) {
  const auto lines = ListConfigFields(RunConfig::descriptor());
  bool found = false;
  for (const auto& line : lines) {
    if (line == "reward_shards (uint32, default 1)") found = true;
  }
  EXPECT_TRUE(found);
}

TEST(Config, FingerprintIgnoresSpellingButNotValues) {
  auto fingerprint = [](const std::string& text) {
    RunConfig cfg;
    ParseTextConfig("run.textproto", text, {}, &cfg);
    return ConfigFingerprint(cfg.reward());
  };
  const std::string plain = fingerprint("");
  // The default written out, with a comment, is the same model definition.
  EXPECT_EQ(fingerprint("# the default H\nreward {\n  window: 16\n}\n"), plain);
  EXPECT_EQ(fingerprint("reward { training { steps: 600 } }"), plain);
  EXPECT_NE(fingerprint("reward { window: 8 }"), plain);
  EXPECT_NE(fingerprint("reward { training { steps: 601 } }"), plain);
  EXPECT_EQ(plain.size(), 16u);
}

TEST(Config, FingerprintCanLeaveOutFieldsByPath) {
  RunConfig a, b;
  ParseTextConfig("a.textproto", "reward { window: 8 }", {}, &a);
  ParseTextConfig("b.textproto", "reward { window: 8 score: SCORE_SOFTMAX_BATCH } world { height: 32 }", {}, &b);
  EXPECT_NE(ConfigFingerprint(a), ConfigFingerprint(b));
  EXPECT_EQ(ConfigFingerprint(a, {"reward.score", "world"}), ConfigFingerprint(b, {"reward.score", "world"}));
  EXPECT_NE(ConfigFingerprint(a, {"reward.score"}), ConfigFingerprint(b, {"reward.score"}));
  EXPECT_THROW(ConfigFingerprint(a, {"reward.nonexistent"}), std::invalid_argument);
  EXPECT_THROW(ConfigFingerprint(a, {"reward.window.x"}), std::invalid_argument);
}

TEST(Config, ConfigToTextSpellsOutDefaults) {
  RunConfig cfg;
  const std::string text = ConfigToText(cfg);
  EXPECT_NE(text.find("reward_shards: 1"), std::string::npos) << text;
  EXPECT_NE(text.find("window: 16"), std::string::npos) << text;
}

}  // namespace
}  // namespace lift
