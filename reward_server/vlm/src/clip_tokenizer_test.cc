// The CLIP tokenizer: hand-computed ids on a tiny vocabulary, and the ids of
// the independent Python tokenizer on the synthetic full-size vocabulary.
#include "lift/reward/clip_tokenizer.h"

#include <gtest/gtest.h>

#include <fstream>

#include "mineclip_fixture.h"

namespace lift::reward {
namespace {

std::string WriteVocab(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// Byte ids: printable bytes 33..126 first (id = byte - 33); "</w>" adds 256.
constexpr int64_t Id(char c) { return static_cast<int64_t>(c) - 33; }

TEST(ClipTokenizerTest, HandMadeVocabulary) {
  ClipTokenizer tok(WriteVocab("tiny.txt", "#version: 0.2\nc o\nco w</w>\nm i\nmi l\nmil k</w>\n"));
  EXPECT_EQ(tok.merges(), 5);
  EXPECT_EQ(tok.bos(), 517);
  EXPECT_EQ(tok.eos(), 518);
  EXPECT_EQ(tok.vocab_size(), 519);
  EXPECT_EQ(tok.EncodeIds("milk a cow"), (std::vector<int64_t>{516, 256 + Id('a'), 513}));
  // "cows": c o -> co, no "co w" merge without the word end.
  EXPECT_EQ(tok.EncodeIds("Cows"), (std::vector<int64_t>{512, Id('w'), 256 + Id('s')}));
  EXPECT_EQ(tok.EncodeIds("  MILK!!  "), (std::vector<int64_t>{516, Id('!'), 256 + Id('!')}));
  const auto row = tok.Encode("milk");
  ASSERT_EQ(row.size(), 77u);
  EXPECT_EQ(row[0], 517);
  EXPECT_EQ(row[1], 516);
  EXPECT_EQ(row[2], 518);
  EXPECT_EQ(row[3], 0);
  EXPECT_EQ(tok.Encode("")[1], 518);
  EXPECT_EQ(tok.EncodeIds("<|endoftext|>"), (std::vector<int64_t>{518}));
}

TEST(ClipTokenizerTest, TruncatesTo75Ids) {
  ClipTokenizer tok(WriteVocab("tiny2.txt", "#version: 0.2\nc o\n"));
  std::string text;
  for (int i = 0; i < 100; ++i) text += "c ";
  const auto row = tok.Encode(text);
  ASSERT_EQ(row.size(), 77u);
  EXPECT_EQ(row[0], tok.bos());
  EXPECT_EQ(row[75], 256 + Id('c'));
  EXPECT_EQ(row[76], tok.eos());
}

TEST(ClipTokenizerTest, PreTokenizer) {
  using V = std::vector<std::string>;
  EXPECT_EQ(ClipTokenizer::PreTokenize("It's 12 o'clock"), (V{"it", "'s", "1", "2", "o", "'", "clock"}));
  EXPECT_EQ(ClipTokenizer::PreTokenize("hello,world ..'s"), (V{"hello", ",", "world", "..'", "s"}));
  EXPECT_EQ(ClipTokenizer::PreTokenize("we'll they're"), (V{"we", "'ll", "they", "'re"}));
  EXPECT_EQ(ClipTokenizer::PreTokenize("a<|endoftext|>b"), (V{"a", "<|endoftext|>", "b"}));
  EXPECT_EQ(ClipTokenizer::PreTokenize(" \t\n "), V{});
  EXPECT_EQ(ClipTokenizer::PreTokenize("caf\xc3\xa9!"), (V{"caf\xc3\xa9", "!"}));
}

TEST(ClipTokenizerTest, Errors) {
  try {
    ClipTokenizer tok(WriteVocab("bad.txt", "#version: 0.2\nc o\nabc\n"));
    ADD_FAILURE() << "malformed merge accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
  try {
    ClipTokenizer tok("/nonexistent/bpe_simple_vocab_16e6.txt.gz");
    ADD_FAILURE() << "missing file accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/bpe_simple_vocab_16e6.txt.gz"), std::string::npos);
  }
  EXPECT_THROW(ClipTokenizer(WriteVocab("empty.txt", "#version: 0.2\n")), std::runtime_error);
}

// The synthetic vocabulary has CLIP's layout: 48894 merges used (ids
// 49406/49407 for the specials), then learned merges a correct reader
// ignores; Python's tokenizer gives the expected ids.
TEST(ClipTokenizerTest, MatchesPythonTokenizer) {
  const std::string dir = testing::MineClipFixture("small");
  const auto cases = nlohmann::json::parse(testing::ReadAll(dir + "/texts.json"));
  for (const char* file : {"/vocab.txt.gz", "/vocab.txt"}) {
    ClipTokenizer tok(dir + file);
    EXPECT_EQ(tok.merges(), ClipTokenizer::kMaxMerges);
    EXPECT_EQ(tok.bos(), 49406);
    EXPECT_EQ(tok.eos(), 49407);
    EXPECT_EQ(tok.vocab_size(), 49408);
    ASSERT_GE(cases.size(), 8u);
    for (const auto& c : cases) {
      const std::string text = c.at("text");
      EXPECT_EQ(tok.Encode(text), c.at("ids").get<std::vector<int64_t>>()) << file << ": '" << text << "'";
    }
  }
}

}  // namespace
}  // namespace lift::reward
