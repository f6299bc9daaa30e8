#include "lift/proposer/prompt.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace lift::proposer {
namespace {

// The paper's appendix "Full Prompt", typed out independently of prompt.cc.
const char* kExpectedCowBucket =
    R"(Below is an instruction that describes a task, paired with an input that provides further context. Write a response that appropriately completes the request.

Instruction:
You are proposing basic skills that a Minecraft agent can learn.
You just began Minecraft game.
Propose one of the most interesting tasks that you can learn from a given situation in the input as 'Target Task'.
Propose several not interesting tasks as 'Negative Tasks'.

Guidelines:
Prioritize using your item in your hand and target entities you face.
And list other possible tasks that are possible but less interesting tasks.
Each task should refer to one specific object in the input.
Make sure that the response is as concise as possible, like a pair of an action and a target object.
Answer with each task of less than 5 words.

----------------------------------------------------------
Input:
You see blocks of grass, grass block, wheat, wood, flower.
You face entities of horse.
You have a diamond sword in your hand.
Response:
Target Task: combat a horse.
Negative Tasks: dig the ground, water the flower, grow a plant.

----------------------------------------------------------
Input:
You see objects of grass, wheat.
You face entities of cow.
You have a bucket in your hand.

Response:
Target Task:)";

TEST(PromptTest, ExactTextForCowAndBucket) {
  const SceneText scene = ParseSceneSpec("objects=grass,wheat;entities=cow;item=bucket");
  EXPECT_EQ(BuildPrompt(scene), kExpectedCowBucket);
}

TEST(PromptTest, EmptyListsAndHandSayNothing) {
  const std::string prompt = BuildPrompt(SceneText{});
  const std::string tail =
      "Input:\nYou see objects of nothing.\nYou face entities of nothing.\n"
      "You have nothing in your hand.\n\nResponse:\nTarget Task:";
  ASSERT_GE(prompt.size(), tail.size());
  EXPECT_EQ(prompt.substr(prompt.size() - tail.size()), tail);
}

TEST(PromptTest, SeveralEntitiesAndArticles) {
  SceneText scene;
  scene.objects = {"grass block", "wood"};
  scene.entities = {"sheep", "spider"};
  scene.item = "shears";
  const std::string prompt = BuildPrompt(scene);
  EXPECT_NE(prompt.find("You see objects of grass block, wood.\nYou face entities of sheep, "
                        "spider.\nYou have shears in your hand.\n"),
            std::string::npos);
  EXPECT_EQ(ItemPhrase("diamond sword"), "a diamond sword");
  EXPECT_EQ(ItemPhrase("egg"), "an egg");
  EXPECT_EQ(ItemPhrase("wool"), "wool");
  EXPECT_EQ(ItemPhrase(""), "nothing");
  EXPECT_EQ(ItemPhrase("a stick"), "a stick");
}

TEST(PromptTest, SceneSpecParsing) {
  const SceneText s = ParseSceneSpec(" item = diamond_sword ; entities=zombie,cow;blocks=grass_block");
  EXPECT_EQ(s.item, "diamond sword");
  EXPECT_EQ(s.entities, (std::vector<std::string>{"zombie", "cow"}));
  EXPECT_EQ(s.objects, (std::vector<std::string>{"grass block"}));
  EXPECT_EQ(ParseSceneSpec(SceneSpec(s)), s);
  EXPECT_EQ(ParseSceneSpec("item=nothing").item, "");
  EXPECT_EQ(ParseSceneSpec(""), SceneText{});
  EXPECT_THROW(ParseSceneSpec("colour=red"), std::invalid_argument);
  EXPECT_THROW(ParseSceneSpec("objects"), std::invalid_argument);
  EXPECT_THROW(ParseSceneSpec("item=a;item=b"), std::invalid_argument);
}

TEST(PromptTest, HashFollowsText) {
  const SceneText a = ParseSceneSpec("objects=grass;item=bucket");
  const SceneText b = ParseSceneSpec("objects=grass;item=shears");
  EXPECT_EQ(PromptHash(BuildPrompt(a)), PromptHash(BuildPrompt(a)));
  EXPECT_NE(PromptHash(BuildPrompt(a)), PromptHash(BuildPrompt(b)));
}

}  // namespace
}  // namespace lift::proposer
