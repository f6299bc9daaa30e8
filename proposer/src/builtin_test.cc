#include "lift/proposer/builtin.h"

#include <gtest/gtest.h>

#include <set>

#include "lift/proposer/parser.h"

namespace lift::proposer {
namespace {

SceneText Scene(std::vector<std::string> objects, std::vector<std::string> entities, std::string item) {
  return SceneText{std::move(objects), std::move(entities), std::move(item)};
}

std::string Target(const BuiltinProposer& b, const SceneText& s, const std::string& key = "k", int attempt = 0) {
  Result<ParsedReply> r = ParseReply(b.Reply(s, key, attempt));
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return r.ok() ? r->target : "";
}

TEST(BuiltinTest, ToolOnItsEntityComesFirst) {
  BuiltinOptions o;
  o.paraphrase = false;
  BuiltinProposer b(o);
  EXPECT_EQ(Target(b, Scene({"grass", "grass block"}, {"cow"}, "bucket")), "milk a cow");
  EXPECT_EQ(Target(b, Scene({"grass"}, {"sheep"}, "shears")), "shear a sheep");
  EXPECT_EQ(Target(b, Scene({"grass"}, {"chicken"}, "diamond sword")), "hunt a chicken");
  EXPECT_EQ(Target(b, Scene({"grass"}, {"zombie", "cow"}, "diamond sword")), "kill a zombie");
  EXPECT_EQ(Target(b, Scene({"grass"}, {"sheep", "spider"}, "diamond sword")), "kill a spider");
  EXPECT_EQ(Target(b, Scene({"grass block", "leaves", "wood"}, {}, "")), "chop a tree");
  EXPECT_EQ(Target(b, Scene({"water", "grass"}, {}, "bucket")), "fill the bucket with water");
  EXPECT_EQ(Target(b, Scene({"grass"}, {"pig"}, "")), "chase a pig");
  EXPECT_EQ(Target(b, Scene({}, {}, "beef")), "eat the beef");
  EXPECT_EQ(Target(b, Scene({}, {}, "")), "explore");
  // Nearest entity first when the tool fits both.
  EXPECT_EQ(Target(b, Scene({}, {"pig", "cow"}, "diamond sword")), "kill a pig");
}

TEST(BuiltinTest, ReplyHasPaperFormAndNegatives) {
  BuiltinOptions o;
  o.num_negatives = 3;
  BuiltinProposer b(o);
  const std::string reply = b.Reply(Scene({"grass", "flower", "water"}, {"cow"}, "bucket"), "s", 0);
  EXPECT_EQ(reply.rfind("Target Task: ", 0), 0u) << reply;
  EXPECT_NE(reply.find("\nNegative Tasks: "), std::string::npos) << reply;
  Result<ParsedReply> r = ParseReply(reply);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->negatives.size(), 3u);
  for (const auto& n : r->negatives) EXPECT_NE(n, r->target);
}

TEST(BuiltinTest, DeterministicForASeedAndVariedAcrossSeeds) {
  const SceneText s = Scene({"grass", "wood", "water"}, {"cow", "sheep"}, "diamond sword");
  BuiltinOptions o;
  o.seed = 7;
  EXPECT_EQ(BuiltinProposer(o).Reply(s, "a", 0), BuiltinProposer(o).Reply(s, "a", 0));
  std::set<std::string> replies;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    o.seed = seed;
    replies.insert(BuiltinProposer(o).Reply(s, "a", 0));
  }
  EXPECT_GT(replies.size(), 1u) << "paraphrases never vary with the seed";
  o.paraphrase = false;
  std::set<std::string> canonical;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    o.seed = seed;
    canonical.insert(BuiltinProposer(o).Reply(s, "a", 0));
  }
  EXPECT_EQ(canonical.size(), 1u);
}

TEST(BuiltinTest, InfeasibleRateProducesOffTargetTasks) {
  const SceneText s = Scene({"grass"}, {"cow"}, "bucket");
  BuiltinOptions o;
  o.paraphrase = false;
  o.infeasible_rate = 0.5;
  BuiltinProposer b(o);
  int off_target = 0;
  const int n = 400;
  for (int i = 0; i < n; ++i) {
    const std::string t = Target(b, s, "key" + std::to_string(i));
    if (t != "milk a cow") ++off_target;
  }
  // Binomial(400, 0.5): 5 sigma is +-50.
  EXPECT_GT(off_target, 150);
  EXPECT_LT(off_target, 250);
  o.infeasible_rate = 0;
  BuiltinProposer clean(o);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(Target(clean, s, "key" + std::to_string(i)), "milk a cow");
}

TEST(BuiltinTest, UnknownNamesGetGenericTasks) {
  BuiltinOptions o;
  o.paraphrase = false;
  BuiltinProposer b(o);
  EXPECT_EQ(Target(b, Scene({}, {"creeper"}, "diamond sword")), "kill the creeper");
  EXPECT_EQ(Target(b, Scene({}, {}, "torch")), "use the torch");
  EXPECT_EQ(Target(b, Scene({"obsidian"}, {}, "")), "collect obsidian");
}

}  // namespace
}  // namespace lift::proposer
