// Multi-process tests of lift-proposer: the real binary (LIFT_BIN_DIR) on
// loopback DDS with a per-test run id, an in-process mock OpenAI server on
// 127.0.0.1, kill + restart from the proposal cache.
#include "lift/proposer/service.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "lift/dds/endpoint.h"
#include "lift/dds/seq.h"
#include "lift/dds/topics.h"
#include "lift/proposer/store.h"
#include "lift/testing/process.h"
#include "mock_openai_server.h"

namespace lift::proposer {
namespace {

using Clock = std::chrono::steady_clock;

std::string UniqueRun() {
  static int counter = 0;
  return "tprop" + std::to_string(getpid()) + "_" + std::to_string(counter++);
}

// A loopback port nothing listens on.
int ClosedPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
  socklen_t len = sizeof(addr);
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  close(fd);
  return ntohs(addr.sin_port);
}

using lift::testing::BinDir;
using lift::testing::Child;

// stdout only: the commands' output is compared exactly.
lift::testing::ShellResult Stdout(const std::string& command) {
  return lift::testing::Shell(command, /*with_stderr=*/false);
}

// Sends sig and waits up to `deadline`; the exit code, or -1 when it did not
// exit (or was killed by a signal).
int StopAndExitCode(Child& child, int sig, std::chrono::seconds deadline) {
  return child.Stop(sig, deadline) ? child.ExitCode() : -1;
}

struct TaskSeen {
  std::string instruction;
  uint32_t revision = 0;
  std::string backend;
};

// Collects Tasks (new reader: transient-local history included) until n
// distinct task ids or the deadline.
std::map<std::string, TaskSeen> CollectTasks(const dds::ParticipantPtr& pp, const std::string& run, size_t n,
                                             std::chrono::seconds deadline) {
  dds::Reader<lift_msgs_Task> reader(pp, dds::RunPartition(run));
  std::map<std::string, TaskSeen> out;
  const auto until = Clock::now() + deadline;
  while (out.size() < n && Clock::now() < until) {
    (void)reader.Take(
        [&](const lift_msgs_Task& t, const dds_sample_info_t&) {
          out[dds::GetString(t.task_id)] = {dds::GetString(t.instruction), t.revision, dds::GetString(t.backend)};
        },
        std::chrono::milliseconds(100));
  }
  return out;
}

// The newest Status values of the proposer whose values satisfy `done`, or
// the last seen when the deadline passes.
std::map<std::string, double> WaitStatus(const dds::ParticipantPtr& pp, const std::string& run,
                                         uint64_t not_incarnation,
                                         const std::function<bool(const std::map<std::string, double>&)>& done,
                                         std::chrono::seconds deadline, uint64_t* incarnation) {
  dds::Reader<lift_msgs_Status> reader(pp, dds::RunPartition(run));
  std::map<std::string, double> last;
  const auto until = Clock::now() + deadline;
  bool finished = false;
  while (!finished && Clock::now() < until) {
    (void)reader.Take(
        [&](const lift_msgs_Status& s, const dds_sample_info_t&) {
          if (dds::GetString(s.role) != "proposer" || s.incarnation == not_incarnation) return;
          std::map<std::string, double> v;
          for (uint32_t i = 0; i < s.values._length; ++i) {
            v[dds::GetString(s.values._buffer[i].name)] = s.values._buffer[i].value;
          }
          last = v;
          *incarnation = s.incarnation;
          if (done(v)) finished = true;
        },
        std::chrono::milliseconds(100));
  }
  return last;
}

double Get(const std::map<std::string, double>& v, const std::string& k) {
  auto it = v.find(k);
  return it == v.end() ? 0 : it->second;
}

void PublishScene(dds::Writer<lift_msgs_Scene>* w, const std::string& run, const std::string& setup, uint32_t seed,
                  const std::vector<std::string>& blocks, const std::vector<std::string>& entities,
                  const std::string& item, uint64_t incarnation = 7) {
  lift_msgs_Scene s{};
  dds::SetString(s.start_state, setup + "/" + std::to_string(seed));
  dds::SetString(s.run_id, run);
  dds::SetString(s.setup, setup);
  s.world_seed = seed;
  std::vector<std::array<char, 33>> b, e;
  dds::BorrowStrings(&s.blocks_seen, blocks, &b);
  dds::BorrowStrings(&s.entities_faced, entities, &e);
  dds::SetString(s.item_in_hand, item);
  s.actor_id = 0;
  s.incarnation = incarnation;
  ASSERT_TRUE(w->Write(s).ok());
}

class ServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    bin_ = BinDir();
    ASSERT_EQ(access((bin_ + "/lift-proposer").c_str(), X_OK), 0) << "no lift-proposer in " << bin_;
    run_ = UniqueRun();
    dir_ = ::testing::TempDir() + "/" + run_;
    // Fresh: the name is pid-based, and pids come round again on a busy machine (a directory left
    // by an earlier process with this pid held a filled proposal cache once).
    ASSERT_EQ(std::system(("rm -rf '" + dir_ + "' && mkdir -p '" + dir_ + "'").c_str()), 0);
  }
  std::string WriteConfig(const std::string& proposer_body) {
    const std::string path = dir_ + "/run.textproto";
    std::ofstream out(path);
    out << "run_id: \"" << run_ << "\"\nrun_dir: \"" << dir_ << "/run\"\n"
        << "dds { status_period_s: 0.2 }\nproposer {\n"
        << proposer_body << "\n}\n";
    return path;
  }
  std::string bin_, run_, dir_;
};

TEST_F(ServiceTest, RestartRepublishesFromTheCacheWithoutAskingTheLlm) {
  testing::MockOpenAiServer llm;
  const std::string config = WriteConfig(
      "backend: \"openai\"\nprepublish_training_states: false\n"
      "openai { base_url: \"" +
      llm.base_url() + "\" health_timeout_s: 5 }");
  auto pp = dds::MakeParticipant({});
  dds::Writer<lift_msgs_Scene> scenes(pp, dds::RunPartition(run_));
  PublishScene(&scenes, run_, "milk_cow", 171529, {"grass", "grass block"}, {"cow"}, "bucket");
  PublishScene(&scenes, run_, "kill_zombie", 171529, {"grass"}, {"zombie"}, "diamond sword");
  PublishScene(&scenes, run_, "collect_logs", 171529, {"wood", "leaves"}, {}, "");

  std::map<std::string, TaskSeen> first;
  uint64_t first_incarnation = 0;
  {
    Child proposer("proposer", {bin_ + "/lift-proposer", "serve", "--config", config}, dir_ + "/p1.log");
    first = CollectTasks(pp, run_, 3, std::chrono::seconds(30));
    ASSERT_EQ(first.size(), 3u) << proposer.LogText();
    for (const auto& [id, t] : first) {
      EXPECT_EQ(t.instruction, "milk a cow") << id;  // the mock's reply
      EXPECT_EQ(t.backend, "openai");
      EXPECT_EQ(t.revision, 0u);
    }
    const auto status = WaitStatus(
        pp, run_, 0, [](const auto& v) { return Get(v, "successes") >= 3; }, std::chrono::seconds(10),
        &first_incarnation);
    EXPECT_EQ(Get(status, "requests"), 3) << proposer.LogText();
    EXPECT_EQ(Get(status, "scenes"), 3);
    EXPECT_EQ(StopAndExitCode(proposer, SIGTERM, std::chrono::seconds(10)), 0) << proposer.LogText();
  }
  const size_t llm_requests = llm.requests().size();
  EXPECT_EQ(llm_requests, 3u);
  int bad = 0;
  EXPECT_EQ(ReadProposalFile(dir_ + "/run/proposals.jsonl", &bad).size(), 3u);

  // Restart: the same scenes are still there (transient-local), the tasks
  // come back from the cache, and the LLM is not asked again.
  Child proposer("proposer", {bin_ + "/lift-proposer", "--config", config}, dir_ + "/p2.log");
  const auto second = CollectTasks(pp, run_, 3, std::chrono::seconds(30));
  ASSERT_EQ(second.size(), 3u) << proposer.LogText();
  for (const auto& [id, t] : second) {
    EXPECT_EQ(t.instruction, first[id].instruction);
    EXPECT_EQ(t.revision, first[id].revision);
  }
  uint64_t second_incarnation = 0;
  const auto status = WaitStatus(
      pp, run_, first_incarnation, [](const auto& v) { return Get(v, "republished") >= 3 && Get(v, "unchanged") >= 3; },
      std::chrono::seconds(15), &second_incarnation);
  EXPECT_NE(second_incarnation, first_incarnation);
  EXPECT_EQ(Get(status, "republished"), 3) << proposer.LogText();
  EXPECT_EQ(Get(status, "unchanged"), 3) << proposer.LogText();
  EXPECT_EQ(Get(status, "requests"), 0) << proposer.LogText();
  EXPECT_EQ(llm.requests().size(), llm_requests);

  // A later scene of the same actor incarnation (an episode start) does not
  // change the task.
  PublishScene(&scenes, run_, "milk_cow", 171529, {"water"}, {}, "bucket");
  const auto repeat = WaitStatus(
      pp, run_, first_incarnation, [](const auto& v) { return Get(v, "changed_kept") >= 1; }, std::chrono::seconds(15),
      &second_incarnation);
  EXPECT_EQ(Get(repeat, "changed_kept"), 1) << proposer.LogText();
  EXPECT_EQ(Get(repeat, "scenes.repeat"), 1) << proposer.LogText();
  EXPECT_EQ(Get(repeat, "requests"), 0) << proposer.LogText();
  // The first scene of a restarted actor (new incarnation) that differs is
  // proposed again (revision 1).
  PublishScene(&scenes, run_, "milk_cow", 171529, {"water"}, {}, "bucket", 8);
  const auto changed = WaitStatus(
      pp, run_, first_incarnation, [](const auto& v) { return Get(v, "successes") >= 1; }, std::chrono::seconds(15),
      &second_incarnation);
  EXPECT_EQ(Get(changed, "requests"), 1) << proposer.LogText();
  const auto third = CollectTasks(pp, run_, 3, std::chrono::seconds(10));
  ASSERT_EQ(third.count("milk_cow/171529"), 1u);
  EXPECT_EQ(third.at("milk_cow/171529").revision, 1u);
  EXPECT_EQ(StopAndExitCode(proposer, SIGINT, std::chrono::seconds(10)), 0) << proposer.LogText();
}

TEST_F(ServiceTest, UnreachableLlmFallsBackToBuiltinOrExits) {
  const std::string config = WriteConfig(
      "backend: \"openai\"\nprepublish_training_states: false\n"
      "openai { base_url: \"http://127.0.0.1:" +
      std::to_string(ClosedPort()) +
      "/v1\" health_timeout_s: 0.5 connect_timeout_s: 0.2 "
      "on_unreachable: \"exit\" }");
  Child exits("exits", {bin_ + "/lift-proposer", "--config", config}, dir_ + "/exit.log");
  ASSERT_TRUE(exits.WaitExit(std::chrono::seconds(15))) << exits.LogText();
  EXPECT_EQ(exits.ExitCode(), 1) << exits.LogText();
  EXPECT_NE(exits.LogText().find("LLM server unreachable"), std::string::npos) << exits.LogText();

  // on_unreachable "fallback": the builtin proposer answers for the run.
  auto pp = dds::MakeParticipant({});
  dds::Writer<lift_msgs_Scene> scenes(pp, dds::RunPartition(run_));
  PublishScene(&scenes, run_, "shear_sheep", 171529, {"grass"}, {"sheep"}, "shears");
  Child falls_back("falls_back",
                   {bin_ + "/lift-proposer", "--config", config, "--set", "proposer.openai.on_unreachable=fallback"},
                   dir_ + "/fallback.log");
  const auto tasks = CollectTasks(pp, run_, 1, std::chrono::seconds(30));
  ASSERT_EQ(tasks.size(), 1u) << falls_back.LogText();
  EXPECT_EQ(tasks.begin()->second.backend, "builtin");
  EXPECT_NE(falls_back.LogText().find("using the builtin proposer"), std::string::npos) << falls_back.LogText();
  EXPECT_EQ(StopAndExitCode(falls_back, SIGTERM, std::chrono::seconds(10)), 0) << falls_back.LogText();
}

TEST_F(ServiceTest, PrecomputeFillsTheCacheOnce) {
  const std::string config = WriteConfig("builtin { paraphrase: false }");
  auto [rc, out] = Stdout(bin_ + "/lift-proposer precompute --config " + config + " 2>/dev/null");
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("40 start states, 40 backend requests"), std::string::npos) << out;
  int bad = 0;
  const auto cached = ReadProposalFile(dir_ + "/run/proposals.jsonl", &bad);
  EXPECT_EQ(cached.size(), 40u);
  EXPECT_EQ(bad, 0);
  auto [rc2, out2] = Stdout(bin_ + "/lift-proposer precompute --config " + config + " 2>/dev/null");
  ASSERT_EQ(rc2, 0) << out2;
  EXPECT_NE(out2.find("40 start states, 0 backend requests"), std::string::npos) << out2;
  EXPECT_NE(out2.find("40 unchanged"), std::string::npos) << out2;

  // Serve pre-publishes all 40 from the cache: no backend request.
  auto pp = dds::MakeParticipant({});
  Child proposer("proposer", {bin_ + "/lift-proposer", "--config", config}, dir_ + "/serve.log");
  const auto tasks = CollectTasks(pp, run_, 40, std::chrono::seconds(30));
  EXPECT_EQ(tasks.size(), 40u) << proposer.LogText();
  uint64_t incarnation = 0;
  const auto status = WaitStatus(
      pp, run_, 0, [](const auto& v) { return Get(v, "unchanged") >= 40; }, std::chrono::seconds(15), &incarnation);
  EXPECT_EQ(Get(status, "republished"), 40) << proposer.LogText();
  EXPECT_EQ(Get(status, "unchanged"), 40) << proposer.LogText();
  EXPECT_EQ(Get(status, "requests"), 0) << proposer.LogText();
  EXPECT_EQ(StopAndExitCode(proposer, SIGTERM, std::chrono::seconds(10)), 0) << proposer.LogText();
}

TEST_F(ServiceTest, PrepublishesTrainingStartStatesWithoutScenes) {
  const std::string config = WriteConfig("");
  auto pp = dds::MakeParticipant({});
  Child proposer("proposer", {bin_ + "/lift-proposer", "--config", config}, dir_ + "/serve.log");
  const auto tasks = CollectTasks(pp, run_, 40, std::chrono::seconds(30));
  ASSERT_EQ(tasks.size(), 40u) << proposer.LogText();
  for (const auto& [id, t] : tasks) {
    EXPECT_EQ(t.backend, "builtin") << id;
    EXPECT_FALSE(t.instruction.empty()) << id;
  }
  EXPECT_EQ(tasks.count("kill_zombie/148055"), 1u);
  EXPECT_EQ(StopAndExitCode(proposer, SIGTERM, std::chrono::seconds(10)), 0) << proposer.LogText();
}

TEST_F(ServiceTest, ParsePromptAndOracleCommands) {
  auto [rc, out] = Stdout(
      "printf 'Sure!\\nTarget Task: **Milk a cow**.\\nNegative Tasks: dig, "
      "explore' | " +
      bin_ + "/lift-proposer parse");
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(out, "{\"target\":\"milk a cow\",\"negatives\":[\"dig\",\"explore\"]}\n");
  auto [rc2, out2] = Stdout("printf 'Target Task: (nothing)' | " + bin_ + "/lift-proposer parse 2>&1");
  EXPECT_EQ(rc2, 1);
  EXPECT_NE(out2.find("nothing"), std::string::npos) << out2;
  auto [rc_refusal, out_refusal] =
      Stdout("printf 'Sorry, I cannot help with that.</s>' | " + bin_ + "/lift-proposer parse 2>&1");
  EXPECT_EQ(rc_refusal, 1);
  EXPECT_NE(out_refusal.find("rejected: refusal ("), std::string::npos) << out_refusal;
  auto [rc_token, out_token] = Stdout("printf 'Target task - milk a cow</s' | " + bin_ + "/lift-proposer parse");
  EXPECT_EQ(rc_token, 0);
  EXPECT_EQ(out_token, "{\"target\":\"milk a cow\",\"negatives\":[]}\n");
  auto [rc3, out3] = Stdout(bin_ +
                            "/lift-proposer prompt --scene "
                            "'objects=grass,wheat;entities=cow;item=bucket'");
  EXPECT_EQ(rc3, 0);
  EXPECT_EQ(out3, BuildPrompt(ParseSceneSpec("objects=grass,wheat;entities=cow;item=bucket")));
  auto [rc4, out4] = Stdout(bin_ + "/lift-proposer oracle");
  EXPECT_EQ(rc4, 0);
  EXPECT_NE(out4.find("task,instruction\nmilk_cow,get milk from a cow\n"), std::string::npos);
  // The oracle CSV is a valid file backend for all 8 tasks.
  std::ofstream(dir_ + "/oracle.csv") << out4;
  FileBackend oracle(dir_ + "/oracle.csv");
  EXPECT_EQ(oracle.size(), 8u);
  auto [rc5, out5] = Stdout(bin_ + "/lift-proposer --set proposer.backend=gpt 2>&1");
  EXPECT_EQ(rc5, 2) << out5;
  EXPECT_NE(out5.find("proposer.backend"), std::string::npos) << out5;
}

TEST(TaskFromProposalTest, FieldsAndBounds) {
  Proposal p;
  p.start_state = "milk_cow/1";
  p.setup = "milk_cow";
  p.world_seed = 1;
  p.instruction = "milk a cow";
  p.negatives = {"dig", "explore"};
  p.backend = "builtin";
  p.prompt_hash = 77;
  p.revision = 4;
  auto e = wire::ToSample(TaskFromProposal(p, "r"));
  EXPECT_EQ(e.truncated, "");
  const lift_msgs_Task& t = e.sample;
  EXPECT_EQ(dds::GetString(t.task_id), "milk_cow/1");
  EXPECT_EQ(dds::GetString(t.run_id), "r");
  EXPECT_EQ(dds::GetString(t.setup), "milk_cow");
  EXPECT_EQ(t.world_seed, 1u);
  EXPECT_EQ(dds::GetString(t.instruction), "milk a cow");
  EXPECT_EQ(dds::StringsToVector(t.negatives), p.negatives);
  EXPECT_EQ(dds::GetString(t.backend), "builtin");
  EXPECT_EQ(t.prompt_hash, 77u);
  EXPECT_EQ(t.revision, 4u);
  p.negatives.assign(20, "x");
  auto cut = wire::ToSample(TaskFromProposal(p, "r"));
  EXPECT_EQ(cut.truncated, "negatives");
  EXPECT_EQ(cut.sample.negatives._length, 16u);
}

}  // namespace
}  // namespace lift::proposer
