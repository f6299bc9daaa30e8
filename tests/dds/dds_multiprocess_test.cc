// Multi-process DDS tests: every test spawns real lift-dds-probe processes
// (LIFT_BIN_DIR) on domain 0 with the embedded localhost config, each test
// under its own run id, so the tests run in parallel with each other and
// with other suites. Every wait is bounded.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "lift/testing/process.h"
#include "subprocess.h"

namespace lift::dds {
namespace {

using lift::testing::BinDir;
using nlohmann::json;
using probe::Subprocess;
using std::chrono::milliseconds;
using std::chrono::seconds;

std::string Probe() { return BinDir() + "/lift-dds-probe"; }

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("lift_dds_mp_" + std::to_string(getpid()) + "_" + name)).string();
}

std::string RunId(const std::string& tag) { return "t" + std::to_string(getpid()) + tag; }

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A probe process; stderr goes to a file for the assertions on logs.
struct ProbeProcess {
  explicit ProbeProcess(const std::string& name, std::vector<std::string> args) : stderr_path(TempPath(name + ".err")) {
    args.insert(args.begin(), Probe());
    process = std::make_unique<Subprocess>(args, std::map<std::string, std::string>{}, stderr_path);
  }
  ~ProbeProcess() { std::filesystem::remove(stderr_path); }
  std::vector<json> Events(const std::string& event) const {
    std::vector<json> out;
    for (const std::string& line : process->lines()) {
      json j = json::parse(line, nullptr, false);
      if (!j.is_discarded() && j.value("event", "") == event) out.push_back(j);
    }
    return out;
  }
  std::vector<json> Samples(const std::string& event) const {
    std::vector<json> out;
    for (const json& e : Events(event)) out.push_back(e["sample"]);
    return out;
  }
  json Summary() const {
    auto s = Events("summary");
    return s.empty() ? json() : s.back();
  }
  std::string Stderr() const { return ReadAll(stderr_path); }
  std::string stderr_path;
  std::unique_ptr<Subprocess> process;
};

std::vector<json> Sorted(std::vector<json> v) {
  std::sort(v.begin(), v.end(), [](const json& a, const json& b) { return a.dump() < b.dump(); });
  return v;
}

struct TopicCase {
  std::string topic;
  size_t size;
};
void PrintTo(const TopicCase& c, std::ostream* os) { *os << c.topic; }

class ExchangeTest : public ::testing::TestWithParam<TopicCase> {};

// Sub first, pub waits for it; every field and every sequence's hash arrives
// as sent.
TEST_P(ExchangeTest, TwoProcessesExchangeValuesExactly) {
  const TopicCase& c = GetParam();
  const std::string run = RunId("x" + c.topic);
  ProbeProcess sub("sub_" + c.topic, {"sub", "--topic", c.topic, "--run", run, "--count", "3", "--timeout-s", "40"});
  ASSERT_TRUE(sub.process->WaitForLine("\"ready\"", seconds(20))) << sub.Stderr();
  ProbeProcess pub("pub_" + c.topic,
                   {"pub", "--topic", c.topic, "--run", run, "--count", "3", "--size", std::to_string(c.size),
                    "--wait-readers", "1", "--wait-s", "30", "--rate-hz", "20"});
  EXPECT_EQ(pub.process->Wait(seconds(60)), 0) << pub.Stderr();
  EXPECT_EQ(sub.process->Wait(seconds(60)), 0) << sub.Stderr();
  // Paced (20 Hz): Status is best-effort, and a burst of 3 back-to-back
  // writes under a loaded machine lost two of them once (best-effort gives
  // no repair); the other topics are reliable and unaffected.
  const std::vector<json> sent = pub.Samples("sent");
  const std::vector<json> got = sub.Samples("sample");
  ASSERT_EQ(sent.size(), 3u);
  EXPECT_EQ(Sorted(got), Sorted(sent));
  for (const json& s : got) EXPECT_EQ(s["run_id"], run);
}

INSTANTIATE_TEST_SUITE_P(EveryTopic, ExchangeTest,
                         ::testing::Values(TopicCase{"scene", 100}, TopicCase{"task", 100},
                                           TopicCase{"task_embedding", 2048}, TopicCase{"trajectory", 200000},
                                           TopicCase{"reward", 256}, TopicCase{"weights", 1000000},
                                           TopicCase{"model", 1000000}, TopicCase{"status", 1000}),
                         [](const ::testing::TestParamInfo<TopicCase>& info) { return info.param.topic; });

// Transient-local: a reader that joins after the writes gets the newest
// sample of every instance and nothing older.
TEST(DdsMultiProcess, LateJoinerGetsLatestTaskAndWeights) {
  const std::string run = RunId("late");
  // 9 tasks over 3 task ids: revisions 1..9, the newest per id are 7, 8, 9.
  ProbeProcess tasks("late_tasks",
                     {"pub", "--topic", "task", "--run", run, "--count", "9", "--keys", "3", "--linger-s", "60"});
  // 3 versions of one Weights instance.
  ProbeProcess weights("late_weights", {"pub", "--topic", "weights", "--run", run, "--count", "3", "--keys", "1",
                                        "--size", "300000", "--linger-s", "60"});
  ASSERT_TRUE(tasks.process->WaitForLine("\"done\"", seconds(20))) << tasks.Stderr();
  ASSERT_TRUE(weights.process->WaitForLine("\"done\"", seconds(20))) << weights.Stderr();
  ProbeProcess task_sub("late_task_sub", {"sub", "--topic", "task", "--run", run, "--count", "3", "--timeout-s", "20",
                                          "--linger-s", "1"});
  ProbeProcess weights_sub("late_weights_sub", {"sub", "--topic", "weights", "--run", run, "--count", "1",
                                                "--timeout-s", "20", "--linger-s", "1"});
  EXPECT_EQ(task_sub.process->Wait(seconds(40)), 0) << task_sub.Stderr();
  EXPECT_EQ(weights_sub.process->Wait(seconds(40)), 0) << weights_sub.Stderr();
  json versions = task_sub.Summary()["versions"];
  std::vector<uint64_t> v = versions.get<std::vector<uint64_t>>();
  std::sort(v.begin(), v.end());
  EXPECT_EQ(v, (std::vector<uint64_t>{7, 8, 9}));
  EXPECT_EQ(weights_sub.Summary()["versions"], json::array({3}));
  const std::vector<json> w = weights_sub.Samples("sample");
  ASSERT_EQ(w.size(), 1u);
  EXPECT_TRUE(w[0]["blob_matches_content_hash"].get<bool>());
  EXPECT_EQ(w[0], weights.Samples("sent").back());
}

// A volatile reader sees only what was written after it matched: the
// trajectories written before it existed never arrive, and a volatile
// Weights reader does not get the stale transient-local history.
TEST(DdsMultiProcess, VolatileReaderGetsNoStaleSamples) {
  const std::string run = RunId("vol");
  ProbeProcess traj("vol_traj", {"pub", "--topic", "trajectory", "--run", run, "--pre-count", "5", "--count", "5",
                                 "--size", "50000", "--wait-readers", "1", "--wait-s", "30", "--linger-s", "2"});
  ProbeProcess weights("vol_weights",
                       {"pub", "--topic", "weights", "--run", run, "--pre-count", "2", "--count", "1", "--keys", "1",
                        "--size", "10000", "--wait-readers", "1", "--wait-s", "30", "--linger-s", "2"});
  ASSERT_TRUE(traj.process->WaitForLine("\"pre_done\"", seconds(20))) << traj.Stderr();
  ASSERT_TRUE(weights.process->WaitForLine("\"pre_done\"", seconds(20))) << weights.Stderr();
  ProbeProcess traj_sub("vol_traj_sub", {"sub", "--topic", "trajectory", "--run", run, "--count", "5", "--timeout-s",
                                         "30", "--linger-s", "1"});
  ProbeProcess weights_sub("vol_weights_sub", {"sub", "--topic", "weights", "--run", run, "--volatile", "--count", "1",
                                               "--timeout-s", "30", "--linger-s", "1"});
  EXPECT_EQ(traj_sub.process->Wait(seconds(45)), 0) << traj_sub.Stderr();
  EXPECT_EQ(weights_sub.process->Wait(seconds(45)), 0) << weights_sub.Stderr();
  EXPECT_EQ(traj_sub.Summary()["versions"], json::array({6, 7, 8, 9, 10}));
  EXPECT_EQ(weights_sub.Summary()["versions"], json::array({3}));
}

// Two runs on one domain, same topics: each reader sees only its own run,
// including transient-local history.
TEST(DdsMultiProcess, TwoRunsNeverSeeEachOther) {
  const std::string a = RunId("isoA");
  const std::string b = RunId("isoB");
  ProbeProcess b_tasks("iso_b_tasks", {"pub", "--topic", "task", "--run", b, "--count", "3", "--linger-s", "60"});
  ProbeProcess b_traj("iso_b_traj", {"pub", "--topic", "trajectory", "--run", b, "--count", "40", "--size", "20000",
                                     "--rate-hz", "20"});
  ASSERT_TRUE(b_tasks.process->WaitForLine("\"done\"", seconds(20))) << b_tasks.Stderr();
  ProbeProcess a_task_sub(
      "iso_a_task_sub", {"sub", "--topic", "task", "--run", a, "--count", "3", "--timeout-s", "30", "--linger-s", "1"});
  ProbeProcess a_traj_sub("iso_a_traj_sub", {"sub", "--topic", "trajectory", "--run", a, "--partition", a + ".shard.*",
                                             "--count", "3", "--timeout-s", "30", "--linger-s", "1"});
  ASSERT_TRUE(a_task_sub.process->WaitForLine("\"ready\"", seconds(20)));
  ASSERT_TRUE(a_traj_sub.process->WaitForLine("\"ready\"", seconds(20)));
  ProbeProcess a_tasks("iso_a_tasks",
                       {"pub", "--topic", "task", "--run", a, "--count", "3", "--wait-readers", "1", "--wait-s", "30"});
  ProbeProcess a_traj("iso_a_traj", {"pub", "--topic", "trajectory", "--run", a, "--count", "3", "--size", "20000",
                                     "--wait-readers", "1", "--wait-s", "30"});
  EXPECT_EQ(a_tasks.process->Wait(seconds(45)), 0) << a_tasks.Stderr();
  EXPECT_EQ(a_traj.process->Wait(seconds(45)), 0) << a_traj.Stderr();
  EXPECT_EQ(a_task_sub.process->Wait(seconds(45)), 0) << a_task_sub.Stderr();
  EXPECT_EQ(a_traj_sub.process->Wait(seconds(45)), 0) << a_traj_sub.Stderr();
  EXPECT_EQ(a_task_sub.Summary()["received"], 3);
  EXPECT_EQ(a_traj_sub.Summary()["received"], 3);
  for (const ProbeProcess* p : {&a_task_sub, &a_traj_sub}) {
    for (const json& s : p->Samples("sample")) EXPECT_EQ(s["run_id"], a);
  }
  EXPECT_EQ(Sorted(a_task_sub.Samples("sample")), Sorted(a_tasks.Samples("sent")));
}

// 4 MB and 32 MB Weights with the shipped localhost config.
TEST(DdsMultiProcess, LargeSamplesArriveIntact) {
  for (const std::string size : {"4000000", "32000000"}) {
    const std::string run = RunId("big" + size);
    ProbeProcess sub("big_sub" + size,
                     {"sub", "--topic", "weights", "--run", run, "--count", "2", "--timeout-s", "60"});
    ASSERT_TRUE(sub.process->WaitForLine("\"ready\"", seconds(20))) << sub.Stderr();
    ProbeProcess pub("big_pub" + size, {"pub", "--topic", "weights", "--run", run, "--count", "2", "--size", size,
                                        "--wait-readers", "1", "--wait-s", "30", "--acks-s", "30"});
    EXPECT_EQ(pub.process->Wait(seconds(90)), 0) << pub.Stderr();
    EXPECT_EQ(sub.process->Wait(seconds(90)), 0) << sub.Stderr();
    const std::vector<json> got = sub.Samples("sample");
    ASSERT_EQ(got.size(), 2u) << size;
    for (const json& s : got) {
      EXPECT_EQ(s["blob"]["length"], std::stoull(size));
      EXPECT_TRUE(s["blob_matches_content_hash"].get<bool>());
    }
    EXPECT_EQ(Sorted(got), Sorted(pub.Samples("sent")));
  }
}

// Trajectories whose sizes disagree are dropped by the receiving helper,
// logged and counted; the process keeps receiving and exits normally.
TEST(DdsMultiProcess, MalformedTrajectoryIsRejectedAndCounted) {
  const std::string run = RunId("bad");
  ProbeProcess sub("bad_sub", {"sub", "--topic", "trajectory", "--run", run, "--validate", "--count", "2",
                               "--timeout-s", "30", "--linger-s", "0.5"});
  ASSERT_TRUE(sub.process->WaitForLine("\"ready\"", seconds(20))) << sub.Stderr();
  ProbeProcess pub("bad_pub",
                   {"pub", "--topic", "trajectory", "--run", run, "--count", "4", "--size", "60000", "--corrupt",
                    "1=frames", "--corrupt", "2=actions", "--wait-readers", "1", "--wait-s", "30"});
  EXPECT_EQ(pub.process->Wait(seconds(45)), 0) << pub.Stderr();
  EXPECT_EQ(sub.process->Wait(seconds(45)), 0) << sub.Stderr();
  const json summary = sub.Summary();
  EXPECT_EQ(summary["received"], 2);
  EXPECT_EQ(summary["dropped"]["dropped.bad_size"], 2);
  std::vector<uint64_t> seqs;
  for (const json& s : sub.Samples("sample")) seqs.push_back(s["seq"].get<uint64_t>());
  EXPECT_EQ(seqs, (std::vector<uint64_t>{0, 3}));
  const std::string log = sub.Stderr();
  EXPECT_NE(log.find("dropped a lift_trajectory sample (bad_size)"), std::string::npos) << log;
  EXPECT_NE(log.find("frames length"), std::string::npos) << log;
  // Rate-limited per reason: the second bad_size drop is counted, not logged.
  size_t lines = 0;
  for (size_t pos = log.find("dropped a lift_trajectory"); pos != std::string::npos;
       pos = log.find("dropped a lift_trajectory", pos + 1)) {
    ++lines;
  }
  EXPECT_EQ(lines, 1u) << log;
}

// Config errors: "lift-dds-probe: config error: FILE:LINE: reason", exit 2.
struct ConfigRun {
  int rc;
  std::string err;
};

ConfigRun RunWithConfig(const std::string& name, const std::string& text, const std::vector<std::string>& extra = {}) {
  const std::string path = TempPath(name + ".textproto");
  {
    std::ofstream out(path);
    out << text;
  }
  std::vector<std::string> args = {"--config", path};
  args.insert(args.end(), extra.begin(), extra.end());
  ProbeProcess p(name, args);
  ConfigRun r{p.process->Wait(seconds(20)), p.Stderr()};
  std::filesystem::remove(path);
  return r;
}

TEST(DdsMultiProcess, MalformedConfigFailsWithFileLineReasonAndExitCode2) {
  const std::string file = TempPath("unknown.textproto");
  ConfigRun unknown = RunWithConfig("unknown", "run_id: \"ok\"\n\nno_such_field: 3\n");
  EXPECT_EQ(unknown.rc, 2) << unknown.err;
  EXPECT_NE(unknown.err.find("config error: " + file + ":3: "), std::string::npos) << unknown.err;
  EXPECT_NE(unknown.err.find("no_such_field"), std::string::npos) << unknown.err;

  ConfigRun bad_value = RunWithConfig("badvalue", "dds {\n  domain: \"zero\"\n}\n");
  EXPECT_EQ(bad_value.rc, 2) << bad_value.err;
  EXPECT_NE(bad_value.err.find(TempPath("badvalue.textproto") + ":2: "), std::string::npos) << bad_value.err;

  ConfigRun semantic = RunWithConfig("semantic", "run_id: \"ok\"\nreward_shards: 0\n");
  EXPECT_EQ(semantic.rc, 2) << semantic.err;
  EXPECT_NE(semantic.err.find(TempPath("semantic.textproto") + ":2: reward_shards must be in"), std::string::npos)
      << semantic.err;

  ConfigRun bad_set = RunWithConfig("badset", "", {"--set", "dds.nope=1"});
  EXPECT_EQ(bad_set.rc, 2) << bad_set.err;
  EXPECT_NE(bad_set.err.find("--set dds.nope=1: no field 'nope'"), std::string::npos) << bad_set.err;
  ConfigRun bad_set_value = RunWithConfig("badsetvalue", "", {"--set", "reward_shards=many"});
  EXPECT_EQ(bad_set_value.rc, 2) << bad_set_value.err;
  EXPECT_NE(bad_set_value.err.find("--set reward_shards=many: bad value"), std::string::npos) << bad_set_value.err;

  ConfigRun ok = RunWithConfig("ok", "run_id: \"fine\"\nreward_shards: 2\n");
  EXPECT_EQ(ok.rc, 0) << ok.err;
  ProbeProcess missing("missing", {"--config", "/nonexistent/run.textproto"});
  EXPECT_EQ(missing.process->Wait(seconds(20)), 2);
  EXPECT_NE(missing.Stderr().find("/nonexistent/run.textproto: cannot open"), std::string::npos);
  ProbeProcess bad_flag("badflag", {"--no-such-flag"});
  EXPECT_EQ(bad_flag.process->Wait(seconds(20)), 2);
}

// lift-bench-dds's latency run splits each sample's one-way latency into
// the writer's part and the delivery, and names the slowest samples.
TEST(DdsMultiProcess, BenchSplitsLatencyIntoWriterAndDelivery) {
  Subprocess bench(
      {BinDir() + "/lift-bench-dds", "--sizes", "20k", "--rounds", "1", "--seconds", "0.5", "--latency-seconds", "1",
       "--latency-rate", "40", "--ddsperf", "", "--run", RunId("bench"), "--json"},
      std::map<std::string, std::string>{}, TempPath("bench.err"));
  ASSERT_EQ(bench.Wait(seconds(90)), 0) << ReadAll(TempPath("bench.err"));
  std::filesystem::remove(TempPath("bench.err"));
  json row;
  for (const std::string& line : bench.lines()) {
    json j = json::parse(line, nullptr, false);
    if (!j.is_discarded() && j.contains("latency_split")) row = j;
  }
  ASSERT_FALSE(row.is_null()) << "no JSON row";
  const json& split = row["latency_split"];
  // 40 Hz for 1 s: about 40 samples (a loaded machine may pace fewer).
  EXPECT_GE(split["n"].get<int>(), 10);
  EXPECT_LE(split["n"].get<int>(), 45);
  for (const char* part : {"total", "write", "delivery"}) {
    EXPECT_TRUE(split[part]["p50_us"].is_number()) << part;
    EXPECT_LE(split[part]["p50_us"].get<double>(), split[part]["max_us"].get<double>()) << part;
  }
  EXPECT_GT(split["write"]["p50_us"].get<double>(), 0);
  // total = write + delivery per sample, and the writer's part is >= 0.
  EXPECT_GE(split["total"]["max_us"].get<double>(), split["delivery"]["max_us"].get<double>());
  ASSERT_EQ(split["slowest"].size(), 1u);
  EXPECT_EQ(split["slowest"][0]["total_us"].get<double>(), split["total"]["max_us"].get<double>());
  EXPECT_TRUE(row["ddsperf_back_to_back"].is_null());
}

}  // namespace
}  // namespace lift::dds
