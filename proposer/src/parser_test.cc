#include "lift/proposer/parser.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace lift::proposer {
namespace {

// The paper's table "A result of task instruction proposal from LLM" (40
// proposals, as printed) and the normal form the parser must produce.
const std::vector<std::pair<std::string, std::string>>& PaperAnswers() {
  static const std::vector<std::pair<std::string, std::string>> v = {
      {"milk entities", "milk entities"},
      {"watering plants", "watering plants"},
      {"water the flower", "water the flower"},
      {"milk a cow", "milk a cow"},
      {"water the cow/sheep", "water the cow/sheep"},
      {"Shear the sheep", "shear the sheep"},
      {"shear a sheep", "shear a sheep"},
      {"cut grass", "cut grass"},
      {"shear a sheep", "shear a sheep"},
      {"shear animals", "shear animals"},
      {"drink water", "drink water"},
      {"observe", "observe"},
      {"observe plants", "observe plants"},
      {"explore", "explore"},
      {"shepherd sheep", "shepherd sheep"},
      {"explore", "explore"},
      {"chase a pig", "chase a pig"},
      {"gather objects", "gather objects"},
      {"collect dirt", "collect dirt"},
      {"walk towards nearest object", "walk towards nearest object"},
      {"kill a chicken", "kill a chicken"},
      {"kill cow", "kill cow"},
      {"harvest plant", "harvest plant"},
      {"attack cow", "attack cow"},
      {"hunt an animal", "hunt an animal"},
      {"herd animals", "herd animals"},
      {"shear sheep", "shear sheep"},
      {"kill a plant", "kill a plant"},
      {"kill a sheep", "kill a sheep"},
      {"shear a sheep", "shear a sheep"},
      {"kill a spider", "kill a spider"},
      {"kill spider", "kill spider"},
      {"(nothing)", ""},  // row 33: the LLM proposed nothing -> rejected
      {"kill spider", "kill spider"},
      {"kill spider", "kill spider"},
      {"combat a zombie", "combat a zombie"},
      {"combat zombie", "combat zombie"},
      {"Harvest grass", "harvest grass"},
      {"slay zombie", "slay zombie"},
      {"kill the zombie", "kill the zombie"},
  };
  return v;
}

TEST(ParserTest, PaperAnswersAsLabelledReplies) {
  ASSERT_EQ(PaperAnswers().size(), 40u);
  for (const auto& [answer, expected] : PaperAnswers()) {
    const std::string reply = "Target Task: " + answer + ".\nNegative Tasks: dig the ground, pick a flower.";
    Result<ParsedReply> r = ParseReply(reply);
    if (expected.empty()) {
      ASSERT_FALSE(r.ok()) << answer;
      EXPECT_EQ(RejectReason(r.status()), "nothing");
      continue;
    }
    ASSERT_TRUE(r.ok()) << answer << ": " << r.status().ToString();
    EXPECT_EQ(r->target, expected);
    EXPECT_EQ(r->negatives, (std::vector<std::string>{"dig the ground", "pick a flower"}));
  }
}

TEST(ParserTest, PaperAnswersAsCompletionsOfThePrompt) {
  // A completion model continues right after "Target Task:".
  int accepted = 0;
  for (const auto& [answer, expected] : PaperAnswers()) {
    Result<ParsedReply> r = ParseReply(" " + answer + ".\nNegative Tasks: dig the ground.\n\n");
    if (expected.empty()) {
      EXPECT_FALSE(r.ok());
      continue;
    }
    ASSERT_TRUE(r.ok()) << answer << ": " << r.status().ToString();
    EXPECT_EQ(r->target, expected);
    EXPECT_EQ(r->negatives, std::vector<std::string>{"dig the ground"});
    ++accepted;
  }
  EXPECT_EQ(accepted, 39);
}

struct Messy {
  const char* reply;
  const char* target;  // "" = rejected
  std::vector<std::string> negatives;
  const char* reason = "";
};

TEST(ParserTest, MessyReplies) {
  const std::vector<Messy> cases = {
      {"Sure! Here is my proposal:\n\n**Target Task:** \"Milk a cow\" - because you hold a "
       "bucket and face a cow.\n**Negative Tasks:**\n1. Dig the ground\n2. Pick a flower\n3. "
       "Explore\n",
       "milk a cow",
       {"dig the ground", "pick a flower", "explore"}},
      {"1. Target Task: kill a zombie\n2. Negative Tasks: dig dirt; pick a flower",
       "kill a zombie",
       {"dig dirt", "pick a flower"}},
      {"target skill: Chop a Tree!", "chop a tree", {}},
      {"TARGET TASK:   hunt   a   CHICKEN  ", "hunt a chicken", {}},
      {"Response: Target Task: kill a spider (it is night).", "kill a spider", {}},
      {"Target Task: \xe2\x80\x9cShear the sheep\xe2\x80\x9d.", "shear the sheep", {}},
      {"Target Task: 'kill a cow'", "kill a cow", {}},
      {"I suggest: hunt a chicken.", "hunt a chicken", {}},
      {"Here are my suggestions:\n- kill a zombie\n- dig the ground", "kill a zombie", {}},
      {"Target Task: (nothing), kill a cow", "kill a cow", {}},
      {"Target Tasks:\n- milk a cow\n- kill a cow\nNegative Tasks:\n- explore", "milk a cow", {"explore"}},
      {"Target Task: milk a cow, which uses the bucket.\nNegative Tasks: milk a cow, dig, dig", "milk a cow", {"dig"}},
      {"```json\n{\"target\": \"Hunt a chicken\", \"negatives\": [\"pick a flower\", "
       "\"explore\"]}\n```",
       "hunt a chicken",
       {"pick a flower", "explore"}},
      {"{\"tasks\": [\"kill a sheep\", \"shear a sheep\"]}", "kill a sheep", {"shear a sheep"}},
      {"Target Task: milk a cow.\nNegative Tasks: dig.\n\n"
       "----------------------------------------------------------\nInput:\nYou see objects of "
       "grass.\nResponse:\nTarget Task: kill zombie",
       "milk a cow",
       {"dig"}},
      {"Target Task: to collect logs", "collect logs", {}},
      {"Target Task: Milk a cow. Negative Tasks: Kill a cow, Explore.", "milk a cow", {"kill a cow", "explore"}},
      {"Target Task:\nShear a sheep\nThis uses the shears you hold.", "shear a sheep", {}},
      {"**Target Task:**\n\n\"Kill a zombie\"\n\n**Negative Tasks:**\n- dig dirt", "kill a zombie", {"dig dirt"}},
      {"<think>\nThe agent holds a bucket. Target Task: maybe kill a cow? No.\n</think>\n\n"
       "Target Task: milk a cow.",
       "milk a cow",
       {}},
      // Negatives as real models write them.
      {"Target Task: milk the cow\nNegative Tasks: 1) chop a tree; 2) kill the sheep",
       "milk the cow",
       {"chop a tree", "kill the sheep"}},
      {"**Target Task:** \"Milk the cow.\"\nNegative Tasks: 1. chop a tree 2. kill the sheep",
       "milk the cow",
       {"chop a tree", "kill the sheep"}},
      {"Target Task: milk the cow\nNegative Tasks: chop a tree, kill the sheep, and shear the sheep.",
       "milk the cow",
       {"chop a tree", "kill the sheep", "shear the sheep"}},
      {"Target Task: milk the cow\nNegative Tasks:\n1. chop a tree\n2. kill the sheep\n\n"
       "These are wrong because the agent holds a bucket.",
       "milk the cow",
       {"chop a tree", "kill the sheep"}},
      {"Target Task: milk the cow\nNegative Tasks: chop a tree, kill the sheep\nBoth ignore the bucket.",
       "milk the cow",
       {"chop a tree", "kill the sheep"}},
      {"Target Task: milk the cow\nNegative Tasks:\nchop a tree\nkill the sheep",
       "milk the cow",
       {"chop a tree", "kill the sheep"}},
      {"Target Task: milk the cow\nNegative Tasks:\n\n- chop a tree\n- kill the sheep",
       "milk the cow",
       {"chop a tree", "kill the sheep"}},
      {"Target Task: 1. milk the cow 2. kill the cow", "milk the cow", {}},
      // Rejections.
      {"", "", {}, "empty"},
      {"   \n\n  ", "", {}, "empty"},
      {"Target Task: (nothing)\n", "", {}, "nothing"},
      {"Target Task: None.", "", {}, "nothing"},
      {"Target Task: collect as many logs from the biggest tree in the forest as you can", "", {}, "too_long"},
      {"Negative Tasks: dig the ground", "", {}, "no_target"},
      {"Target Task: ...", "", {}, "empty"},
      {"<think>I am not sure what to propose.", "", {}, "empty"},
  };
  for (const Messy& c : cases) {
    Result<ParsedReply> r = ParseReply(c.reply);
    if (std::string(c.target).empty()) {
      ASSERT_FALSE(r.ok()) << "accepted '" << c.reply << "' as '" << r->target << "'";
      EXPECT_EQ(RejectReason(r.status()), c.reason) << c.reply << ": " << r.status().ToString();
      continue;
    }
    ASSERT_TRUE(r.ok()) << c.reply << ": " << r.status().ToString();
    EXPECT_EQ(r->target, c.target) << c.reply;
    if (!c.negatives.empty()) {
      EXPECT_EQ(r->negatives, c.negatives) << c.reply;
    }
  }
}

// testdata/replies.jsonl: replies of the kinds local servers return, one
// JSON object a line: {"kind", "reply", then "target" (and optionally
// "negatives") when accepted, or "reason" (the RejectReason key)}.
std::string CorpusPath() {
  // ctest sets LIFT_SOURCE_DIR; a binary run by hand finds the file next to this source.
  if (const char* root = std::getenv("LIFT_SOURCE_DIR")) {
    return std::string(root) + "/proposer/src/testdata/replies.jsonl";
  }
  const std::string here = __FILE__;
  return here.substr(0, here.rfind('/')) + "/testdata/replies.jsonl";
}

TEST(ParserTest, ReplyCorpus) {
  std::ifstream in(CorpusPath());
  ASSERT_TRUE(in) << "cannot open " << CorpusPath();
  std::set<std::string> kinds;
  int replies = 0;
  int line_number = 0;
  std::string line;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    const nlohmann::json c = nlohmann::json::parse(line, nullptr, false);
    ASSERT_FALSE(c.is_discarded()) << "replies.jsonl:" << line_number << ": not JSON";
    ASSERT_NE(c.contains("target"), c.contains("reason")) << "replies.jsonl:" << line_number;
    ++replies;
    kinds.insert(c.at("kind").get<std::string>());
    const std::string reply = c.at("reply").get<std::string>();
    const std::string where =
        "replies.jsonl:" + std::to_string(line_number) + " (" + c.at("kind").get<std::string>() + "): " + reply;
    const Result<ParsedReply> r = ParseReply(reply);
    if (c.contains("reason")) {
      if (r.ok()) {
        ADD_FAILURE() << where << "\n  accepted as '" << r->target << "'";
        continue;
      }
      EXPECT_EQ(RejectReason(r.status()), c["reason"].get<std::string>()) << where << "\n  " << r.status().message();
      continue;
    }
    if (!r.ok()) {
      ADD_FAILURE() << where << "\n  rejected: " << r.status().message();
      continue;
    }
    EXPECT_EQ(r->target, c["target"].get<std::string>()) << where;
    if (c.contains("negatives")) {
      EXPECT_EQ(r->negatives, c["negatives"].get<std::vector<std::string>>()) << where;
    }
  }
  EXPECT_GE(replies, 40);
  for (const char* kind :
       {"plain", "eos_token", "chat_template", "separator", "list", "quotes", "explanation", "several", "intro", "json",
        "refusal", "question", "empty", "over_long", "no_action", "no_target", "lead_in"}) {
    EXPECT_EQ(kinds.count(kind), 1u) << "no reply of kind " << kind;
  }
}

// Found by lift_fuzz_reply: what is left after a leading "to " was not
// stripped again, so the normal form of "to 'cut' grass" changed when
// normalized twice.
TEST(ParserTest, NormalFormIsAFixedPoint) {
  for (const char* text : {"to 'cut' grass", "to  to milk a cow", "$;  to 't dow", "to (shear) a sheep.", "to"}) {
    const std::string once = NormalizeTask(text);
    EXPECT_EQ(NormalizeTask(once), once) << text;
  }
  EXPECT_EQ(NormalizeTask("to 'cut' grass"), "cut' grass");
  // A lead-in's remainder is normalized too.
  auto parsed = ParseReply("I would 'cut' the grass.");
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  EXPECT_EQ(NormalizeTask(parsed->target), parsed->target);
}

// Found by lift_fuzz_reply: a stray 0xFF in a reply reached the JSON writer,
// which throws on invalid UTF-8. Invalid bytes and control characters go;
// valid UTF-8 stays.
TEST(ParserTest, OnlyValidUtf8ReachesTheTask) {
  EXPECT_EQ(NormalizeTask("milk\xff a \x01"
                          "cow"),
            "milk a cow");
  EXPECT_EQ(NormalizeTask("milk\xc3\xa9 a cow"), "milk\xc3\xa9 a cow");  // e-acute kept
  EXPECT_EQ(NormalizeTask("cut\xe2\x80 grass"), "cut grass");            // truncated sequence
  // Surrogates, overlong forms and code points past U+10FFFF are no UTF-8.
  EXPECT_EQ(NormalizeTask("cut\xed\xa0\x80 grass"), "cut grass");
  EXPECT_EQ(NormalizeTask("cut\xe0\x80\xaf grass"), "cut grass");
  EXPECT_EQ(NormalizeTask("cut\xf4\x90\x80\x80 grass"), "cut grass");
  EXPECT_EQ(NormalizeTask("cut\xf0\x9f\x8c\xb1 grass"), "cut\xf0\x9f\x8c\xb1 grass");  // U+1F331 kept
  auto parsed = ParseReply("Target Task: shear \xff\xfe a sheep");
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  EXPECT_EQ(ToJson(*parsed), "{\"target\":\"shear a sheep\",\"negatives\":[]}");
}

TEST(ParserTest, ChatTokensAreNotPartOfTheTask) {
  // Every way a token can end the paper's completion form.
  for (const char* token : {"</s>", "</s", "</", "<", "<|eot_id|>", "<|eot_id", "<|im_end|>", "<|im_end", "<|end|>",
                            "<|endoftext|>", "<end_of_turn>", "<end_of_turn", "<eos>", "[/INST", "<|end_of_text|>"}) {
    Result<ParsedReply> r = ParseReply(std::string(" milk a cow") + token);
    ASSERT_TRUE(r.ok()) << token << ": " << r.status().ToString();
    EXPECT_EQ(r->target, "milk a cow") << token;
  }
  // A stray token between words separates them.
  Result<ParsedReply> r = ParseReply("Target Task: milk<s>a cow");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->target, "milk a cow");
  // Text that only looks like a token stays.
  r = ParseReply("Target Task: walk to the <left> side");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->target, "walk to the <left> side");
}

TEST(ParserTest, HugeRepliesAreRejectedUnread) {
  const Result<ParsedReply> r = ParseReply("Target Task: milk a cow " + std::string(kMaxReplyBytes, 'o'));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(RejectReason(r.status()), "too_long");
  // Just under the bound, a reply full of token openers parses (and fast: the
  // token match looks at a bounded window).
  std::string many;
  while (many.size() + 40 < kMaxReplyBytes) many += "<|x ";
  const Result<ParsedReply> ok = ParseReply(many + "\nTarget Task: milk a cow");
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_EQ(ok->target, "milk a cow");
}

TEST(ParserTest, TaskShape) {
  for (const char* task : {"milk a cow", "explore", "observe", "watering plants", "water the cow/sheep",
                           "walk towards nearest object", "fish", "find a mob to fight", "escape from the spider"}) {
    EXPECT_TRUE(CheckTaskShape(task).ok()) << task << ": " << CheckTaskShape(task).ToString();
  }
  const std::vector<std::pair<const char*, const char*>> rejected = {
      {"i'm sorry", "refusal"},
      {"as an ai language model", "refusal"},
      {"i cannot help with that", "refusal"},
      {"could you clarify the scene", "question"},
      {"how many cows are there", "question"},
      {"cow", "no_action"},
      {"a cow", "no_action"},
      {"it depends", "no_action"},
      {"milking is fun", "no_action"},
      {"42 cows", "no_action"},
  };
  for (const auto& [task, reason] : rejected) {
    EXPECT_EQ(RejectReason(CheckTaskShape(task)), reason) << task;
  }
  // Every proposal of the paper's table but "(nothing)" is a task shape.
  for (const auto& [answer, expected] : PaperAnswers()) {
    if (!expected.empty()) {
      EXPECT_TRUE(CheckTaskShape(expected).ok()) << expected;
    }
  }
}

TEST(ParserTest, WordBoundIsConfigurable) {
  ParseOptions strict;
  strict.max_words = 4;
  EXPECT_TRUE(ParseReply("Target Task: walk towards nearest object", strict).ok());
  Result<ParsedReply> r = ParseReply("Target Task: walk towards the nearest object", strict);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(RejectReason(r.status()), "too_long");
  EXPECT_TRUE(ParseReply("Target Task: walk towards the nearest object").ok());
}

TEST(ParserTest, NegativesAreBounded) {
  ParseOptions o;
  o.max_negatives = 2;
  // Negatives must read as tasks too: "a b" starts with an article and is dropped.
  Result<ParsedReply> r = ParseReply("Target Task: explore\nNegative Tasks: dig b, chop d, cut f, pick h", o);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->negatives, (std::vector<std::string>{"dig b", "chop d"}));
}

TEST(ParserTest, JsonOutput) {
  ParsedReply p;
  p.target = "milk a cow";
  p.negatives = {"dig \"the\" ground"};
  EXPECT_EQ(ToJson(p), R"({"target":"milk a cow","negatives":["dig \"the\" ground"]})");
}

}  // namespace
}  // namespace lift::proposer
