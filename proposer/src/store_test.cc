#include "lift/proposer/store.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "lift/proposer/backend.h"

namespace lift::proposer {
namespace {

std::string TempDir() {
  static int counter = 0;
  const std::string dir =
      ::testing::TempDir() + "/proposer_store_" + std::to_string(getpid()) + "_" + std::to_string(counter++);
  return dir;
}

Proposal Make(const std::string& state, const std::string& instruction, const std::string& key, uint32_t revision) {
  Proposal p;
  p.start_state = state;
  p.setup = state.substr(0, state.find('/'));
  p.world_seed = static_cast<uint32_t>(std::stoul(state.substr(state.find('/') + 1)));
  p.scene.objects = {"grass", "wood"};
  p.scene.entities = {"cow"};
  p.scene.item = "bucket";
  p.instruction = instruction;
  p.negatives = {"dig the ground"};
  p.backend = "builtin";
  p.backend_key = key;
  p.prompt_hash = 42;
  p.revision = revision;
  p.raw_reply = "Target Task: " + instruction + ".\n\"quoted\" \xff";
  return p;
}

TEST(StoreTest, JsonRoundTrip) {
  const Proposal p = Make("milk_cow/171529", "milk a cow", "k", 3);
  Result<Proposal> q = ProposalFromJson(ProposalToJson(p));
  ASSERT_TRUE(q.ok()) << q.status().ToString();
  EXPECT_EQ(q->start_state, p.start_state);
  EXPECT_EQ(q->world_seed, 171529u);
  EXPECT_EQ(q->scene, p.scene);
  EXPECT_EQ(q->instruction, "milk a cow");
  EXPECT_EQ(q->negatives, p.negatives);
  EXPECT_EQ(q->revision, 3u);
  EXPECT_EQ(q->prompt_hash, 42u);
  EXPECT_FALSE(ProposalFromJson("{\"start_state\": 1}").ok());
  EXPECT_FALSE(ProposalFromJson("not json").ok());
}

TEST(StoreTest, ReloadKeepsTheLastProposalPerStartStateOfThisBackend) {
  const std::string path = TempDir() + "/sub/proposals.jsonl";
  {
    ProposalStore store(path, "A");
    EXPECT_TRUE(store.Current().empty());
    ASSERT_TRUE(store.Append(Make("milk_cow/1", "milk a cow", "A", 0)).ok());
    ASSERT_TRUE(store.Append(Make("kill_cow/1", "kill a cow", "A", 0)).ok());
    Proposal changed = Make("milk_cow/1", "get milk from a cow", "A", 1);
    changed.scene.item = "shears";
    ASSERT_TRUE(store.Append(changed).ok());
    ASSERT_TRUE(store.Append(Make("kill_cow/1", "hunt a cow", "B", 1)).ok());
    EXPECT_EQ(store.CurrentFor("kill_cow/1")->instruction, "kill a cow");
  }
  ProposalStore store(path, "A");
  const auto current = store.Current();
  ASSERT_EQ(current.size(), 2u);
  EXPECT_EQ(current[0].start_state, "kill_cow/1");
  EXPECT_EQ(current[0].instruction, "kill a cow");
  EXPECT_EQ(current[1].instruction, "get milk from a cow");
  EXPECT_EQ(store.MaxRevision("kill_cow/1"), 1);  // counts other backends' revisions too
  EXPECT_EQ(store.MaxRevision("nope/1"), -1);
  EXPECT_EQ(store.other_backend_lines(), 1);
  // Both scenes of milk_cow/1 can be found.
  const SceneText original = Make("milk_cow/1", "", "A", 0).scene;
  ASSERT_TRUE(store.Find("milk_cow/1", original, 42).has_value());
  EXPECT_EQ(store.Find("milk_cow/1", original, 42)->instruction, "milk a cow");
  EXPECT_FALSE(store.Find("milk_cow/1", original, 43).has_value());
  ProposalStore other(path, "B");
  ASSERT_EQ(other.Current().size(), 1u);
  EXPECT_EQ(other.Current()[0].instruction, "hunt a cow");
}

TEST(StoreTest, TruncatedLastLineIsSkipped) {
  const std::string path = TempDir() + "/proposals.jsonl";
  {
    ProposalStore store(path, "A");
    ASSERT_TRUE(store.Append(Make("milk_cow/1", "milk a cow", "A", 0)).ok());
  }
  {
    std::ofstream out(path, std::ios::app);
    out << "{\"start_state\": \"kill_cow/1\", \"instr";
  }
  ProposalStore store(path, "A");
  EXPECT_EQ(store.Current().size(), 1u);
  EXPECT_EQ(store.bad_lines(), 1);
}

TEST(StoreTest, FileBackendReadsCsvAndCaches) {
  const std::string dir = TempDir();
  {
    ProposalStore store(dir + "/proposals.jsonl", "A");
    ASSERT_TRUE(store.Append(Make("milk_cow/1", "milk a cow", "A", 0)).ok());
  }
  FileBackend replay(dir + "/proposals.jsonl");
  ProposalRequest req;
  req.start_state = "milk_cow/1";
  req.setup = "milk_cow";
  Result<BackendReply> r = replay.Ask(req);
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r->fixed.has_value());
  EXPECT_EQ(r->fixed->target, "milk a cow");
  EXPECT_EQ(r->fixed->negatives, std::vector<std::string>{"dig the ground"});

  {
    std::ofstream csv(dir + "/oracle.csv");
    csv << "task,instruction,negatives\n"
           "milk_cow,get milk from a cow,kill a cow;explore\n"
           "# a comment\n"
           "\"shear_sheep\",\"shear a sheep, and get some wool\"\n"
           "kill_cow/5,kill this particular cow\n";
  }
  FileBackend oracle(dir + "/oracle.csv");
  req.start_state = "milk_cow/171529";
  r = oracle.Ask(req);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->fixed->target, "get milk from a cow");
  EXPECT_EQ(r->fixed->negatives, (std::vector<std::string>{"kill a cow", "explore"}));
  req.start_state = "shear_sheep/1";
  req.setup = "shear_sheep";
  EXPECT_EQ(oracle.Ask(req)->fixed->target, "shear a sheep, and get some wool");
  req.start_state = "kill_cow/5";
  req.setup = "kill_cow";
  EXPECT_EQ(oracle.Ask(req)->fixed->target, "kill this particular cow");
  req.start_state = "kill_cow/6";
  EXPECT_TRUE(oracle.Ask(req).status().IsNotFound());

  {
    std::ofstream bad(dir + "/bad.csv");
    bad << "task,instruction\nmilk_cow\n";
  }
  try {
    FileBackend b(dir + "/bad.csv");
    FAIL() << "a row without instruction was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(FileBackend(dir + "/missing.csv"), std::runtime_error);
  EXPECT_EQ(SplitCsvLine("a,\"b,\"\"c\"\"\",d"), (std::vector<std::string>{"a", "b,\"c\"", "d"}));
  EXPECT_THROW(SplitCsvLine("\"open"), std::invalid_argument);
}

}  // namespace
}  // namespace lift::proposer
