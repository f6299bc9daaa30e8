#include "lift/monitor/monitor.h"

#include <dds/ddsi/ddsi_xt_typeinfo.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>

#include <atomic>
#include <sstream>
#include <thread>

#include "lift/common/hash.h"
#include "lift/dds/endpoint.h"
#include "lift/dds/seq.h"
#include "lift/dds/status_publisher.h"
#include "lift/testing/process.h"

namespace lift::monitor {
namespace {

using namespace std::chrono_literals;

std::string UniqueRun() {
  static int counter = 0;
  return "tmon" + std::to_string(getpid()) + "x" + std::to_string(counter++);
}

MonitorOptions Options(const std::string& run, std::chrono::milliseconds duration) {
  MonitorOptions o;
  o.run_id = run;
  o.duration = duration;
  return o;
}

// lift_monitor_testpub in its own process: type information travels only
// over SEDP, so a writer in the monitor's own process would have none.
class Publisher {
 public:
  Publisher(const std::string& run, const std::string& topic, int period_ms, int frames) {
    const std::string bin = lift::testing::BinDir() + "/lift_monitor_testpub";
    std::vector<std::string> args = {bin,
                                     "--run",
                                     run,
                                     "--topic",
                                     topic,
                                     "--period-ms",
                                     std::to_string(period_ms),
                                     "--frames",
                                     std::to_string(frames),
                                     "--duration",
                                     "30"};
    pid_ = fork();
    if (pid_ == 0) {
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(bin.c_str(), argv.data());
      _exit(127);
    }
  }
  ~Publisher() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      int status = 0;
      waitpid(pid_, &status, 0);
    }
  }
  // Trajectory.frames as the publisher fills it.
  static uint64_t FramesHash(int frames) {
    std::vector<uint8_t> blob(frames);
    for (size_t i = 0; i < blob.size(); ++i) blob[i] = static_cast<uint8_t>(i * 7 + 3);
    return Hash64(blob.data(), blob.size());
  }

 private:
  pid_t pid_ = -1;
};

TEST(MonitorTest, EchoDecodesTransientLocalTaskThroughTypeDiscovery) {
  const std::string run = UniqueRun();
  Publisher publisher(run, "task", 20, 0);
  // Written once at the publisher's start: only the history delivers it.
  std::this_thread::sleep_for(500ms);
  MonitorOptions o = Options(run, 8000ms);
  o.max_samples = 1;
  Monitor monitor(o);
  std::ostringstream out;
  EXPECT_EQ(monitor.Echo("lift_task", out), 0);
  const std::string text = out.str();
  EXPECT_NE(text.find("task_id: \"milk_cow/4\""), std::string::npos) << text;
  EXPECT_NE(text.find("instruction: \"milk a \\\"cow\\\"\""), std::string::npos) << text;
  EXPECT_NE(text.find("world_seed: 4"), std::string::npos) << text;
  EXPECT_NE(text.find("revision: 9"), std::string::npos) << text;
  EXPECT_NE(text.find("reliable transient-local"), std::string::npos) << text;
  // The writer is named by its role once its Status arrived, else its process.
  EXPECT_TRUE(text.find("testpub.5@") != std::string::npos || text.find("lift_monitor_testpub@") != std::string::npos)
      << text;
}

TEST(MonitorTest, EchoShowsLargeSequencesBySizeAndHash) {
  const std::string run = UniqueRun();
  Publisher publisher(run, "trajectory", 20, 5000);
  MonitorOptions o = Options(run, 8000ms);
  o.max_samples = 2;
  Monitor monitor(o);
  std::ostringstream out;
  EXPECT_EQ(monitor.Echo("lift_trajectory", out), 0);
  const std::string text = out.str();
  EXPECT_NE(text.find("frames: <5000 x octet, 5000 bytes, hash " + HashHex(Publisher::FramesHash(5000)) + ">"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("log_probs: [-0.5, -1.25]"), std::string::npos) << text;
  EXPECT_NE(text.find("actor_id: 3, env_id: 1"), std::string::npos) << text;
  EXPECT_EQ(text.find("<error"), std::string::npos) << text;
}

TEST(MonitorTest, HzCountsSamplesPerWriter) {
  const std::string run = UniqueRun();
  Publisher publisher(run, "trajectory", 10, 20000);
  Monitor monitor(Options(run, 2500ms));
  std::ostringstream out;
  ASSERT_EQ(monitor.Hz("lift_trajectory", out), 0) << out.str();
  const std::string text = out.str();
  // The total row: "lift_trajectory  (all 1)  <samples>  <rate> ...".
  std::istringstream lines(text);
  std::string line;
  long samples = -1;
  double rate = -1;
  while (std::getline(lines, line)) {
    if (line.rfind("lift_trajectory", 0) == 0 && line.find("(all 1)") != std::string::npos) {
      std::istringstream fields(line);
      std::string topic, all, one;
      fields >> topic >> all >> one >> samples >> rate;
    }
  }
  // At most one sample per 10 ms period over 2.5 s, and some arrive.
  ASSERT_GT(samples, 0) << text;
  EXPECT_LE(samples, 260) << text;
  EXPECT_GT(rate, 0) << text;
  EXPECT_LT(rate, 101) << text;
  EXPECT_NE(text.find("20.1 kB"), std::string::npos) << text;  // 20000 B of frames + header
}

TEST(MonitorTest, ListShowsTopicsTypesAndRoles) {
  const std::string run = UniqueRun();
  auto pp = lift::dds::MakeParticipant({});
  lift::dds::StatusPublisher status(pp, run, "actor", 7, 100ms);
  status.SetState("running");
  Publisher publisher(run, "trajectory", 50, 100);
  Monitor monitor(Options(run, 1500ms));
  std::ostringstream out;
  EXPECT_EQ(monitor.List(out), 0);
  const std::string text = out.str();
  EXPECT_NE(text.find("lift_trajectory"), std::string::npos) << text;
  EXPECT_NE(text.find("lift::msgs::Trajectory"), std::string::npos) << text;
  EXPECT_NE(text.find("lift_status"), std::string::npos) << text;
  EXPECT_NE(text.find(run + ".shard.0"), std::string::npos) << text;
  EXPECT_NE(text.find("actor.7"), std::string::npos) << text;
  EXPECT_NE(text.find("testpub.5"), std::string::npos) << text;
}

TEST(MonitorTest, StatusTableShowsEveryProcessWithLag) {
  const std::string run = UniqueRun();
  auto pp = lift::dds::MakeParticipant({});
  lift::dds::StatusPublisher learner(pp, run, "learner", 0, 100ms);
  learner.SetProvider([](lift::dds::StatusReport* r) { r->policy_version = 12; });
  lift::dds::StatusPublisher actor(pp, run, "actor", 2, 100ms);
  actor.SetProvider([](lift::dds::StatusReport* r) {
    r->policy_version = 9;
    r->values["steps_per_s"] = 41.5;
  });
  actor.SetState("running");
  Monitor monitor(Options(run, 1000ms));
  std::ostringstream out;
  EXPECT_EQ(monitor.StatusTable(out), 0);
  const std::string text = out.str();
  std::istringstream lines(text);
  std::string line;
  bool saw_actor = false, saw_learner = false;
  while (std::getline(lines, line)) {
    std::istringstream f(line);
    std::string role, id, run_col, host, pid, inc, version, lag;
    f >> role >> id >> run_col >> host >> pid >> inc >> version >> lag;
    if (role == "actor") {
      saw_actor = true;
      EXPECT_EQ(id, "2");
      EXPECT_EQ(version, "9");
      EXPECT_EQ(lag, "3");
      EXPECT_NE(line.find("steps_per_s=41.5"), std::string::npos) << line;
      EXPECT_NE(line.find("running"), std::string::npos) << line;
    }
    if (role == "learner") saw_learner = true;
  }
  EXPECT_TRUE(saw_actor) << text;
  EXPECT_TRUE(saw_learner) << text;
}

TEST(MonitorTest, StatusTableFailsWhenNothingRuns) {
  Monitor monitor(Options(UniqueRun(), 300ms));
  std::ostringstream out;
  EXPECT_EQ(monitor.StatusTable(out), 1);
  EXPECT_NE(out.str().find("no Status heartbeats"), std::string::npos);
}

// Hand-built type and bytes: XCDR1 and XCDR2 layouts, truncation.
std::shared_ptr<DynamicType> Prim(uint8_t tk, const char* name) {
  auto t = std::make_shared<DynamicType>();
  t->kind_ = DynamicType::Kind::kPrimitive;
  t->primitive = tk;
  t->name_ = name;
  return t;
}

std::shared_ptr<DynamicType> TestStruct(uint16_t extensibility) {
  auto s = std::make_shared<DynamicType>();
  s->kind_ = DynamicType::Kind::kStruct;
  s->name_ = "T";
  s->extensibility = extensibility;
  auto str = std::make_shared<DynamicType>();
  str->kind_ = DynamicType::Kind::kString;
  str->name_ = "string";
  auto seq = std::make_shared<DynamicType>();
  seq->kind_ = DynamicType::Kind::kSequence;
  seq->element = Prim(DDS_XTypes_TK_UINT16, "uint16");
  s->members = {{"a", false, false, Prim(DDS_XTypes_TK_BYTE, "octet")},
                {"b", false, false, Prim(DDS_XTypes_TK_UINT64, "uint64")},
                {"s", false, false, str},
                {"v", false, false, seq}};
  return s;
}

TEST(DynamicTypeTest, DecodesXcdr1AndXcdr2Alignment) {
  // XCDR1 final: a@0, b aligned to 8 -> @8, s len@16 "hi\0"@20, v len@24, 2 x u16.
  std::vector<uint8_t> v1 = {0, 1, 0, 0,  // CDR_LE
                             5, 0, 0, 0, 0,   0,   0, 0, 42, 0, 0, 0, 0, 0, 0, 0,
                             3, 0, 0, 0, 'h', 'i', 0, 0, 2,  0, 0, 0, 7, 0, 8, 0};
  EXPECT_EQ(TestStruct(DDS_XTypes_IS_FINAL)->Format(v1.data(), v1.size(), {}), "{a: 5, b: 42, s: \"hi\", v: [7, 8]}");
  // XCDR2 appendable: DHEADER, a@4, b aligned to 4 -> @8, s@16, v@24.
  std::vector<uint8_t> v2 = {0,  9, 0, 0,  // D_CDR2_LE
                             28, 0, 0, 0, 5,   0,   0, 0, 42, 0, 0, 0, 0, 0, 0, 0,
                             3,  0, 0, 0, 'h', 'i', 0, 0, 2,  0, 0, 0, 7, 0, 8, 0};
  EXPECT_EQ(TestStruct(DDS_XTypes_IS_APPENDABLE)->Format(v2.data(), v2.size(), {}),
            "{a: 5, b: 42, s: \"hi\", v: [7, 8]}");
  // Truncated: the decoded prefix and an error, never a crash.
  const std::string cut = TestStruct(DDS_XTypes_IS_APPENDABLE)->Format(v2.data(), 18, {});
  EXPECT_NE(cut.find("<error: "), std::string::npos) << cut;
  // A sequence length beyond the sample.
  std::vector<uint8_t> bad = v1;
  bad[28] = 0xff;
  bad[29] = 0xff;
  EXPECT_NE(TestStruct(DDS_XTypes_IS_FINAL)->Format(bad.data(), bad.size(), {}).find("<error: "), std::string::npos);
}

}  // namespace
}  // namespace lift::monitor
