// A multi-host run on one machine: three network namespaces ("hosts")
// joined by veth pairs to a bridge in the first one, private addresses
// 10.213.7.0/24 that exist only inside them, multicast off, unicast peers
// from `./deploy/lift config --peers` (one file per host, each with its own
// interface address).
//
//   head   10.213.7.1  learner, proposer, reward server (or the monitor)
//   hostA  10.213.7.2  actor 0 (or a test publisher)
//   hostB  10.213.7.3  actor 1 (or a test publisher)
//
// Plumbing test: publishers on both actor hosts, lift-monitor hz on the
// head sees both writers with data. Training test (real binaries, tiny
// config): the learner advances policy versions and receives trajectory
// segments from both actor hosts. Needs root and `ip netns`; skips (saying
// so) otherwise. Namespaces and processes are removed even when a check
// fails (fixture TearDown).
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "lift/testing/process.h"
#include "lift/testing/run_checks.h"

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

using lift::testing::Env;
using lift::testing::Exists;
using lift::testing::ReadFile;
using lift::testing::Shell;
using lift::testing::ShellResult;
using lift::testing::Tail;

class NetnsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (geteuid() != 0) GTEST_SKIP() << "needs root to create network namespaces (CI runs as root)";
    if (Shell("ip netns list").rc != 0) GTEST_SKIP() << "`ip netns` is unavailable (iproute2 missing?)";
    source_ = Env("LIFT_SOURCE_DIR");
    bin_ = Env("LIFT_BIN_DIR");
    ASSERT_FALSE(source_.empty() || bin_.empty()) << "run through ctest (LIFT_SOURCE_DIR/LIFT_BIN_DIR)";
    static int counter = 0;
    const std::string tag = std::to_string(getpid()) + "n" + std::to_string(counter++);
    run_id_ = "tn" + tag;
    dir_ = "/tmp/lift-netns-test-" + tag;
    ns_ = {"lifthead" + tag, "liftA" + tag, "liftB" + tag};
    ASSERT_EQ(Shell("rm -rf " + dir_ + " && mkdir -p " + dir_ + "/state").rc, 0);
    // Probe: creating a namespace can fail in unprivileged containers.
    ShellResult probe = Shell("ip netns add " + ns_[0]);
    if (probe.rc != 0) GTEST_SKIP() << "cannot create a network namespace: " << probe.out;
    created_ = true;
    const std::string br = "br" + tag.substr(0, 8);
    std::vector<std::string> setup = {"ip netns add " + ns_[1],
                                      "ip netns add " + ns_[2],
                                      In(0, "ip link set lo up"),
                                      In(1, "ip link set lo up"),
                                      In(2, "ip link set lo up"),
                                      In(0, "ip link add br0 type bridge"),
                                      In(0, "ip addr add 10.213.7.1/24 dev br0"),
                                      In(0, "ip link set br0 up")};
    for (int k = 1; k <= 2; ++k) {
      const std::string head_end = "h" + std::to_string(k), host_end = "e" + std::to_string(k);
      // One veth pair per actor host: one end on the head's bridge.
      setup.push_back("ip link add " + head_end + " netns " + ns_[0] + " type veth peer name " + host_end + " netns " +
                      ns_[k]);
      setup.push_back(In(0, "ip link set " + head_end + " master br0 up"));
      setup.push_back(In(k, "ip addr add 10.213.7." + std::to_string(k + 1) + "/24 dev " + host_end));
      setup.push_back(In(k, "ip link set " + host_end + " up"));
    }
    for (const std::string& cmd : setup) {
      ShellResult r = Shell(cmd);
      ASSERT_EQ(r.rc, 0) << cmd << ": " << r.out;
    }
    // The hosts route to each other over their veth, and nowhere else (no
    // default route: traffic never leaves these namespaces).
    ShellResult route = Shell(In(1, "ip -4 route get 10.213.7.3"));
    ASSERT_EQ(route.rc, 0) << route.out;
    EXPECT_NE(route.out.find("dev e1"), std::string::npos) << route.out;
    EXPECT_NE(Shell(In(1, "ip -4 route get 192.0.2.1")).rc, 0);
    // One Cyclone config per host, written by the deploy tool.
    for (int k = 0; k < 3; ++k) {
      ShellResult cfg = Shell("cd " + dir_ + " && " + source_ +
                              "/deploy/lift config --peers 10.213.7.1,10.213.7.2,10.213.7.3 --address 10.213.7." +
                              std::to_string(k + 1) + " --max-participants 16 --out " + Config(k));
      ASSERT_EQ(cfg.rc, 0) << cfg.out;
      if (k == 0) config_output_ = cfg.out;
    }
  }

  void TearDown() override {
    if (!created_) return;
    Shell("LIFT_STATE_DIR=" + dir_ + "/state " + source_ + "/deploy/lift stop --all --timeout 20");
    for (const std::string& ns : ns_) {
      // Whatever still runs inside (the namespace lives as long as they do).
      Shell("for p in $(ip netns pids " + ns + " 2>/dev/null); do kill -KILL $p; done");
      Shell("ip netns del " + ns);
    }
    const ShellResult left = Shell("ip netns list | grep -E '" + ns_[0] + "|" + ns_[1] + "|" + ns_[2] + "'");
    EXPECT_NE(left.rc, 0) << "namespaces left behind: " << left.out;
    if (!HasFailure()) Shell("rm -rf " + dir_);
  }

  std::string In(int k, const std::string& cmd) { return "ip netns exec " + ns_[k] + " " + cmd; }
  std::string TinyConfig() { return source_ + "/deploy/configs/tiny.textproto"; }
  // Trains the tiny config's reward model into the test directory.
  void TrainTinyVlm() {
    vlm_ = dir_ + "/vlm.pt";
    ShellResult train =
        Shell("cd " + dir_ + " && timeout 150 " + bin_ + "/lift-vlm --config " + TinyConfig() + " train --out " + vlm_);
    ASSERT_EQ(train.rc, 0) << train.out.substr(train.out.size() > 3000 ? train.out.size() - 3000 : 0);
  }
  // Shell text, to run inside namespace k, that launches roles of the run
  // from host k's own directory (no shared files between hosts).
  std::string LaunchText(int k, const std::string& args) {
    const std::string host_dir = HostDir(k);
    return "mkdir -p " + host_dir + " && cd " + host_dir + " && env LIFT_STATE_DIR=" + dir_ +
           "/state LIFT_BUILD_DIR=" + bin_ + "/.. " + source_ + "/deploy/lift launch --config " + TinyConfig() +
           " --run-id " + run_id_ + " --bin-dir " + bin_ + " --set dds.cyclone_config=" + Config(k) +
           " --set reward.model_path=" + vlm_ + " --set num_actors=2 " + args;
  }
  std::string HostDir(int k) { return dir_ + "/host" + std::to_string(k); }
  std::string RunDir(int k) { return HostDir(k) + "/runs/" + run_id_; }
  size_t LearnerRows() { return lift::testing::ReadMetricsCsv(RunDir(0) + "/metrics/learner.csv").size(); }
  // Polls `done` every second until it holds or `limit` passes.
  bool WaitFor(const std::function<bool()>& done, std::chrono::seconds limit) {
    const auto until = Clock::now() + limit;
    while (!done()) {
      if (Clock::now() > until) return false;
      std::this_thread::sleep_for(1s);
    }
    return true;
  }
  std::string Config(int k) { return dir_ + "/cyclone-host" + std::to_string(k) + ".xml"; }
  // Background command in namespace k; its output in LOG.
  void StartIn(int k, const std::string& cmd, const std::string& log) {
    Shell(In(k, "bash -c '" + cmd + " >" + log + " 2>&1 &'"));
  }

  std::string source_, bin_, run_id_, dir_, config_output_, vlm_;
  std::vector<std::string> ns_;
  bool created_ = false;
};

// Rows "lift_trajectory  <writer>  <samples> ..." of lift-monitor hz.
std::vector<std::pair<std::string, long>> HzWriters(const std::string& out) {
  std::vector<std::pair<std::string, long>> rows;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream f(line);
    std::string topic, writer;
    long samples = -1;
    f >> topic >> writer;
    if (topic != "lift_trajectory" || writer.rfind("(all", 0) == 0) continue;
    f >> samples;
    rows.emplace_back(writer, samples);
  }
  return rows;
}

TEST_F(NetnsTest, DiscoveryAndDataAcrossNamespacesWithUnicastPeers) {
  EXPECT_NE(config_output_.find("7410-7443"), std::string::npos) << config_output_;  // PI 0..16
  const std::string xml = ReadFile(Config(1));
  EXPECT_NE(xml.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos);
  EXPECT_NE(xml.find("address=\"10.213.7.2\""), std::string::npos) << xml;
  EXPECT_NE(xml.find("<Peer Address=\"10.213.7.1\"/>"), std::string::npos) << xml;

  ASSERT_TRUE(Exists(bin_ + "/lift_monitor_testpub") && Exists(bin_ + "/lift-monitor"));
  for (int k = 1; k <= 2; ++k) {
    StartIn(k,
            "CYCLONEDDS_URI=file://" + Config(k) + " " + bin_ + "/lift_monitor_testpub --run " + run_id_ +
                " --topic trajectory --period-ms 50 --frames 100000 --duration 25",
            dir_ + "/pub" + std::to_string(k) + ".log");
  }
  ShellResult hz = Shell(In(0, bin_ + "/lift-monitor --cyclone-config " + Config(0) + " --run-id " + run_id_ +
                                   " --duration 8 hz lift_trajectory"));
  ASSERT_EQ(hz.rc, 0) << hz.out << ReadFile(dir_ + "/pub1.log") << ReadFile(dir_ + "/pub2.log");
  const auto writers = HzWriters(hz.out);
  ASSERT_EQ(writers.size(), 2u) << hz.out;
  for (const auto& [writer, samples] : writers) EXPECT_GT(samples, 10) << writer << "\n" << hz.out;
  // 100 kB samples cross the veth pairs in IP fragments; sizes intact.
  EXPECT_NE(hz.out.find("100.1 kB"), std::string::npos) << hz.out;

  // The head's participant list shows both remote hosts' processes.
  ShellResult list = Shell(
      In(0, bin_ + "/lift-monitor --cyclone-config " + Config(0) + " --run-id " + run_id_ + " --duration 2 list"));
  EXPECT_EQ(list.rc, 0) << list.out;
  EXPECT_NE(list.out.find("participants (2)"), std::string::npos) << list.out;
}

TEST_F(NetnsTest, TrainingRunAcrossThreeHosts) {
  for (const char* b : {"lift-proposer", "lift-reward", "lift-learner", "lift-actor", "lift-vlm"}) {
    if (!Exists(bin_ + "/" + b)) GTEST_SKIP() << bin_ << "/" << b << " is not built";
  }
  ASSERT_NO_FATAL_FAILURE(TrainTinyVlm());
  auto launch = [&](int k, const std::string& role_args) {
    // Tiny iterations take a fraction of a second: keep the learner up while
    // the monitor watches.
    return Shell(In(k, "bash -c '" + LaunchText(k, "--set learner.iterations=100000 " + role_args) + "'"));
  };
  ShellResult head = launch(0, "--role learner,proposer,reward");
  ASSERT_EQ(head.rc, 0) << head.out;
  ShellResult a = launch(1, "--role actor --actors 1 --first-id 0");
  ASSERT_EQ(a.rc, 0) << a.out;
  ShellResult b = launch(2, "--role actor --actors 1 --first-id 1");
  ASSERT_EQ(b.rc, 0) << b.out;

  // Versions advance: the learner logs "iteration I/N vV".
  const std::string learner_log = RunDir(0) + "/logs/learner-0.log";
  const std::regex progress("iteration ([0-9]+)/[0-9]+ v([0-9]+)");
  long version = -1;
  const auto until = Clock::now() + 240s;
  while (Clock::now() < until && version < 2) {
    const std::string log = ReadFile(learner_log);
    for (auto it = std::sregex_iterator(log.begin(), log.end(), progress); it != std::sregex_iterator(); ++it) {
      version = std::max(version, std::atol((*it)[2].str().c_str()));
    }
    // Segments from both actor hosts reach the head (the learner's host).
    std::this_thread::sleep_for(2s);
  }
  ShellResult hz = Shell(In(0, bin_ + "/lift-monitor --cyclone-config " + Config(0) + " --run-id " + run_id_ +
                                   " --duration 10 hz lift_trajectory"));
  EXPECT_GE(version, 2) << ReadFile(learner_log).substr(0, 6000);
  const auto writers = HzWriters(hz.out);
  bool actor0 = false, actor1 = false;
  for (const auto& [writer, samples] : writers) {
    if (writer.rfind("actor.0@", 0) == 0 && samples > 0) actor0 = true;
    if (writer.rfind("actor.1@", 0) == 0 && samples > 0) actor1 = true;
  }
  EXPECT_TRUE(actor0 && actor1) << hz.out;
  // Every process of the three hosts reports Status to the head.
  ShellResult status = Shell(
      In(0, bin_ + "/lift-monitor --cyclone-config " + Config(0) + " --run-id " + run_id_ + " --duration 3 status"));
  EXPECT_NE(status.out.find("learner"), std::string::npos) << status.out;
  EXPECT_TRUE(std::regex_search(status.out, std::regex("\nactor +0 "))) << status.out;
  EXPECT_TRUE(std::regex_search(status.out, std::regex("\nactor +1 "))) << status.out;
}

// Faults on a running three-host training run (SYNC, real binaries, tiny
// config): actor host A's link goes down for 20 s, twice the DDS lease, so
// the head loses A's participant and what A wrote meanwhile; then host B's
// packets are dropped at random (25%, both ways, nftables) for 20 s. The run
// still ends by itself with exit 0, every step once with policy_version ==
// step, every metrics row balanced, no process restarted, and every segment
// the actors built is one the learner received, a sequence gap it counted,
// or a write the actor counted as dropped.
TEST_F(NetnsTest, LinkDownAndPacketLossAndTheRunStillAddsUp) {
  for (const char* b : {"lift-proposer", "lift-reward", "lift-learner", "lift-actor", "lift-vlm"}) {
    if (!Exists(bin_ + "/" + b)) GTEST_SKIP() << bin_ << "/" << b << " is not built";
  }
  constexpr size_t kIterations = 60;
  ASSERT_NO_FATAL_FAILURE(TrainTinyVlm());
  // The head's launch waits for the run's end; its exit code goes to a file.
  const std::string head_rc = dir_ + "/head.rc";
  {
    std::ofstream script(dir_ + "/head.sh");
    script << LaunchText(0, "--wait --set learner.iterations=" + std::to_string(kIterations) +
                                " --role learner,proposer,reward")
           << "\necho $? > " << head_rc << "\n";
  }
  Shell(In(0, "bash -c 'bash " + dir_ + "/head.sh > " + dir_ + "/head.log 2>&1 &'"));
  for (int k = 1; k <= 2; ++k) {
    ShellResult r = Shell(In(k, "bash -c '" +
                                    LaunchText(k, "--set learner.iterations=" + std::to_string(kIterations) +
                                                      " --role actor --actors 1 --first-id " + std::to_string(k - 1)) +
                                    "'"));
    ASSERT_EQ(r.rc, 0) << r.out;
  }
  const std::string learner_log = RunDir(0) + "/logs/learner-0.log";
  auto learner_tail = [&] { return Tail(learner_log, 4000); };
  ASSERT_TRUE(WaitFor([&] { return LearnerRows() >= 3; }, 240s)) << learner_tail();

  // 1. Host A off the network for 20 s.
  const size_t rows_at_cut = LearnerRows();
  ASSERT_EQ(Shell(In(1, "ip link set e1 down")).rc, 0);
  std::this_thread::sleep_for(20s);
  ASSERT_EQ(Shell(In(1, "ip link set e1 up")).rc, 0);
  const size_t rows_at_restore = LearnerRows();
  std::fprintf(stderr, "link down: iterations %zu -> %zu while host A was cut off\n", rows_at_cut, rows_at_restore);
  ASSERT_TRUE(WaitFor([&] { return LearnerRows() >= rows_at_restore + 3; }, 180s))
      << "no progress after the link came back\n"
      << learner_tail();
  ASSERT_LT(LearnerRows(), kIterations) << "the run ended before the packet-loss phase: raise kIterations";

  // 2. Random loss on host B's traffic, both directions, at the receivers.
  const std::vector<std::pair<int, std::string>> loss = {{2, ""}, {0, "ip saddr 10.213.7.3 "}};
  bool loss_applied = true;
  for (const auto& [k, match] : loss) {
    ShellResult r = Shell(In(k,
                             "sh -c \"nft add table inet liftloss && nft add chain inet liftloss in "
                             "'{ type filter hook input priority 0; }' && nft add rule inet liftloss in " +
                                 match + "numgen random mod 100 '<' 25 counter drop\""));
    if (r.rc != 0) {
      loss_applied = false;
      std::fprintf(stderr, "NOTE: nftables random drop unavailable here (%s): packet loss not tested\n", r.out.c_str());
      break;
    }
  }
  if (loss_applied) {
    std::this_thread::sleep_for(20s);
    for (const auto& [k, match] : loss) {
      ShellResult counted = Shell(In(k, "nft list table inet liftloss"));
      std::fprintf(stderr, "packet loss in namespace %d: %s\n", k, counted.out.c_str());
      EXPECT_NE(counted.out.find("counter packets"), std::string::npos) << counted.out;
      EXPECT_EQ(counted.out.find("counter packets 0 "), std::string::npos) << "nothing was dropped: " << counted.out;
    }
  }
  for (const auto& [k, match] : loss) Shell(In(k, "nft delete table inet liftloss"));

  // 3. The run ends by itself.
  ASSERT_TRUE(WaitFor([&] { return Exists(head_rc); }, 300s)) << learner_tail();
  EXPECT_EQ(ReadFile(head_rc), "0\n") << ReadFile(dir_ + "/head.log") << learner_tail();
  // The actors built nothing after the last version; stop them cleanly.
  ShellResult stop = Shell("LIFT_STATE_DIR=" + dir_ + "/state " + source_ + "/deploy/lift stop --all --timeout 20");
  EXPECT_EQ(stop.rc, 0) << stop.out;

  const auto rows = lift::testing::ReadMetricsCsv(RunDir(0) + "/metrics/learner.csv");
  ASSERT_NO_FATAL_FAILURE(lift::testing::ExpectEveryStepOnce(rows, kIterations));
  EXPECT_GT(lift::testing::ExpectRowsBalance(rows), 0);
  const std::optional<lift::testing::LearnerTotals> learner = lift::testing::ParseLearnerTotals(ReadFile(learner_log));
  ASSERT_TRUE(learner.has_value()) << learner_tail();
  double built = 0;
  for (int k = 1; k <= 2; ++k) {
    const std::string log = RunDir(k) + "/logs/actor-" + std::to_string(k - 1) + ".log";
    const lift::testing::ActorTotals actor = lift::testing::ParseActorTotals(ReadFile(log));
    EXPECT_EQ(actor.stops, 1) << "actor " << k - 1 << " restarted or did not stop cleanly\n" << Tail(log);
    built += actor.segments_written + actor.segments_dropped;
    std::fprintf(stderr, "actor %d: %.0f segments written, %.0f write drops\n", k - 1, actor.segments_written,
                 actor.segments_dropped);
  }
  std::fprintf(
      stderr, "learner: received %.0f used %.0f dropped %.0f pending %.0f, sequence gaps %.0f, before first %.0f\n",
      learner->received, learner->used, learner->dropped, learner->pending, learner->seq_gaps, learner->before_first);
  EXPECT_EQ(built, learner->received + learner->seq_gaps + learner->before_first)
      << "segments the actors built vs received + counted gaps";
  EXPECT_EQ(Shell("grep -h '^restarts=' " + RunDir(0) + "/launch/*/procs/learner-0").out, "restarts=0\n");
}

}  // namespace
