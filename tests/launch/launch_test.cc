// ./deploy/lift launch | status | stop and the supervisor behind them.
//
// Stand-in tests: the role binaries are small bash scripts in a temporary
// --bin-dir (started, restarted and stopped by exactly the supervisor code
// that runs the real ones); each behaviour is switched by environment
// variables the supervisor passes through. The real-binary test uses
// LIFT_BIN_DIR's lift-* and the tiny config, and skips (saying why) when
// they are not built.
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <dirent.h>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "lift/testing/process.h"

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

using lift::testing::Env;
using lift::testing::Exists;
using lift::testing::ReadFile;
using lift::testing::Shell;
using lift::testing::ShellResult;

// key=value lines of a supervisor state file.
std::map<std::string, std::string> ReadKv(const std::string& path) {
  std::map<std::string, std::string> kv;
  std::istringstream in(ReadFile(path));
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq != std::string::npos) kv[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return kv;
}

bool Alive(pid_t pid) {
  if (pid <= 0 || kill(pid, 0) != 0) return false;
  // A zombie is not alive.
  std::string stat = ReadFile("/proc/" + std::to_string(pid) + "/stat");
  const auto close = stat.rfind(')');
  return close != std::string::npos && close + 2 < stat.size() && stat[close + 2] != 'Z';
}

// Every live process whose command line mentions `needle`.
std::vector<std::string> ProcessesMentioning(const std::string& needle) {
  std::vector<std::string> found;
  DIR* d = opendir("/proc");
  if (d == nullptr) return found;
  while (dirent* e = readdir(d)) {
    if (e->d_name[0] < '0' || e->d_name[0] > '9') continue;
    const pid_t pid = std::atoi(e->d_name);
    if (pid == getpid() || !Alive(pid)) continue;
    std::string cmd = ReadFile(std::string("/proc/") + e->d_name + "/cmdline");
    for (char& c : cmd)
      if (c == '\0') c = ' ';
    if (cmd.find(needle) != std::string::npos) found.push_back(std::string(e->d_name) + ": " + cmd);
  }
  closedir(d);
  return found;
}

template <typename Pred>
bool WaitFor(std::chrono::milliseconds deadline, Pred pred) {
  const auto until = Clock::now() + deadline;
  while (Clock::now() < until) {
    if (pred()) return true;
    std::this_thread::sleep_for(100ms);
  }
  return pred();
}

// A stand-in role binary: logs its arguments, exits 0 on SIGTERM, and
// STANDIN_<ROLE>_EXIT=N exits N at once, STANDIN_<ROLE>_IGNORE_TERM=1
// ignores SIGTERM, STANDIN_FINISH=FILE makes the learner exit 0 once FILE
// exists.
const char* kStandIn = R"SH(#!/usr/bin/env bash
role="$(basename "$0")"; role="${role#lift-}"; up="${role^^}"
exit_var="STANDIN_${up}_EXIT"; ignore_var="STANDIN_${up}_IGNORE_TERM"
echo "stand-in $role: $*"
[ -n "${!exit_var:-}" ] && exit "${!exit_var}"
if [ -n "${!ignore_var:-}" ]; then trap 'echo "$role ignores SIGTERM"' TERM
else trap 'echo "$role: SIGTERM"; exit 0' TERM; fi
while true; do
  if [ "$role" = learner ] && [ -n "${STANDIN_FINISH:-}" ] && [ -f "$STANDIN_FINISH" ]; then
    echo "learner: finished"; exit 0
  fi
  sleep 0.1
done
)SH";

class LaunchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    source_ = Env("LIFT_SOURCE_DIR");
    bin_ = Env("LIFT_BIN_DIR");
    ASSERT_FALSE(source_.empty() || bin_.empty()) << "run through ctest (LIFT_SOURCE_DIR/LIFT_BIN_DIR)";
    static int counter = 0;
    run_id_ = "tl" + std::to_string(getpid()) + "n" + std::to_string(counter++);
    dir_ = "/tmp/lift-launch-test-" + run_id_;
    ASSERT_EQ(Shell("rm -rf " + dir_ + " && mkdir -p " + dir_ + "/standin " + dir_ + "/state").rc, 0);
    for (const char* role : {"proposer", "reward", "learner", "actor"}) {
      const std::string path = dir_ + "/standin/lift-" + role;
      std::ofstream(path) << kStandIn;
      chmod(path.c_str(), 0755);
    }
    // lift-monitor (config resolution) comes from the build's bin/.
    env_ = "cd " + dir_ + " && LIFT_STATE_DIR=" + dir_ + "/state LIFT_BUILD_DIR=" + bin_ + "/.. ";
    config_ = source_ + "/deploy/configs/tiny.textproto";
  }
  void TearDown() override {
    // Never leave processes behind, whatever failed.
    Shell(env_ + source_ + "/deploy/lift stop --all --timeout 5");
    for (const std::string& p : ProcessesMentioning(dir_)) {
      ADD_FAILURE() << "left behind: " << p;
      kill(std::atoi(p.c_str()), SIGKILL);
    }
    if (!HasFailure()) Shell("rm -rf " + dir_);
  }

  std::string Lift(const std::string& args, const std::string& extra_env = "") {
    return env_ + extra_env + " " + source_ + "/deploy/lift " + args;
  }
  std::string LaunchArgs(const std::string& more = "") {
    return "launch --config " + config_ + " --run-id " + run_id_ + " --bin-dir " + dir_ + "/standin " + more;
  }
  std::string LaunchDir() { return dir_ + "/runs/" + run_id_ + "/launch/" + run_id_; }
  std::map<std::string, std::string> Proc(const std::string& name) { return ReadKv(LaunchDir() + "/procs/" + name); }
  pid_t Pid(const std::string& name) { return std::atoi(Proc(name)["pid"].c_str()); }
  bool AllRunning(const std::vector<std::string>& names) {
    for (const auto& n : names) {
      if (Proc(n)["state"] != "running" || !Alive(Pid(n))) return false;
    }
    return true;
  }

  // Starts `cmd` (a shell line) in its own process group, as a terminal
  // runs a foreground job: Interrupt() then sends SIGINT to the whole group,
  // as Ctrl-C does.
  pid_t Spawn(const std::string& cmd, const std::string& log) {
    const pid_t pid = fork();
    if (pid == 0) {
      setpgid(0, 0);
      execl("/bin/bash", "bash", "-c", ("(" + cmd + ") >" + log + " 2>&1").c_str(), nullptr);
      _exit(127);
    }
    setpgid(pid, pid);
    return pid;
  }
  void Interrupt(pid_t group) { kill(-group, SIGINT); }
  int WaitExit(pid_t pid, std::chrono::seconds deadline) {
    const auto until = Clock::now() + deadline;
    int status = 0;
    while (Clock::now() < until) {
      if (waitpid(pid, &status, WNOHANG) == pid) {
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(100ms);
    }
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    return -1;
  }

  std::string source_, bin_, run_id_, dir_, env_, config_;
};

const std::vector<std::string> kAll = {"proposer-0", "reward-0", "reward-1", "learner-0",
                                       "actor-0",    "actor-1",  "actor-2"};

TEST_F(LaunchTest, LaunchSuperviseStatusStop) {
  ShellResult launch = Shell(Lift(LaunchArgs("--actors 3 --reward-servers 2")));
  ASSERT_EQ(launch.rc, 0) << launch.out;
  EXPECT_NE(launch.out.find("logs/<role>-<id>.log"), std::string::npos) << launch.out;
  ASSERT_TRUE(WaitFor(15s, [&] { return AllRunning(kAll); })) << ReadFile(LaunchDir() + "/supervisor.log");

  // Ids, shards and counts reached the processes.
  const std::string runs = dir_ + "/runs/" + run_id_ + "/logs/";
  EXPECT_NE(ReadFile(runs + "actor-2.log").find("--set num_actors=3"), std::string::npos);
  EXPECT_NE(ReadFile(runs + "actor-2.log").find("--id 2"), std::string::npos);
  EXPECT_NE(ReadFile(runs + "reward-1.log").find("--set reward_shards=2"), std::string::npos);
  EXPECT_NE(ReadFile(runs + "reward-1.log").find("--id 1"), std::string::npos);
  EXPECT_NE(ReadFile(runs + "learner-0.log").find("--set run_id=" + run_id_), std::string::npos);

  std::set<pid_t> seen;
  for (const auto& n : kAll) seen.insert(Pid(n));

  // A crashed actor is restarted with backoff, and the event logged.
  const pid_t actor1 = Pid("actor-1");
  ASSERT_EQ(kill(actor1, SIGKILL), 0);
  ASSERT_TRUE(WaitFor(15s, [&] {
    return Proc("actor-1")["restarts"] == "1" && Proc("actor-1")["state"] == "running" && Pid("actor-1") != actor1 &&
           Alive(Pid("actor-1"));
  })) << ReadFile(LaunchDir() + "/supervisor.log");
  EXPECT_EQ(Proc("actor-1")["last_exit"], "137");
  EXPECT_NE(ReadFile(LaunchDir() + "/supervisor.log").find("actor-1 crashed (exit 137"), std::string::npos);
  seen.insert(Pid("actor-1"));

  // A crashed learner comes back with --resume.
  const pid_t learner = Pid("learner-0");
  ASSERT_EQ(kill(learner, SIGSEGV), 0);
  ASSERT_TRUE(WaitFor(15s, [&] {
    return Proc("learner-0")["restarts"] == "1" && Alive(Pid("learner-0")) && Pid("learner-0") != learner;
  })) << ReadFile(LaunchDir() + "/supervisor.log");
  std::string cmdline = ReadFile("/proc/" + std::to_string(Pid("learner-0")) + "/cmdline");
  EXPECT_NE(cmdline.find(std::string("--resume")), std::string::npos);
  seen.insert(Pid("learner-0"));

  // status: every process, alive, restarts.
  ShellResult status = Shell(Lift("status --run-id " + run_id_));
  EXPECT_EQ(status.rc, 0) << status.out;
  std::regex actor_row("actor-1 +[0-9]+ +yes +running +1 ");
  EXPECT_TRUE(std::regex_search(status.out, actor_row)) << status.out;
  EXPECT_NE(status.out.find("supervisor"), std::string::npos);
  for (const auto& n : kAll) EXPECT_NE(status.out.find(n), std::string::npos) << status.out;

  // A second launch of the same run is refused while it runs.
  EXPECT_NE(Shell(Lift(LaunchArgs())).rc, 0);

  // stop: everything ends, nothing is left behind.
  const pid_t supervisor = std::atoi(ReadFile(LaunchDir() + "/supervisor.pid").c_str());
  ShellResult stop = Shell(Lift("stop --run-id " + run_id_));
  EXPECT_EQ(stop.rc, 0) << stop.out;
  EXPECT_FALSE(Alive(supervisor));
  for (pid_t p : seen) EXPECT_FALSE(Alive(p)) << "pid " << p;
  for (const auto& n : kAll) EXPECT_EQ(Proc(n)["state"], "stopped") << n;
  EXPECT_TRUE(ProcessesMentioning(dir_).empty());
  EXPECT_EQ(Shell(Lift("status --run-id " + run_id_)).rc, 2);  // unregistered now
}

TEST_F(LaunchTest, WaitReturnsWhenTheLearnerFinishes) {
  const std::string finish = dir_ + "/finish";
  const pid_t launch = Spawn(Lift(LaunchArgs("--actors 2 --wait"), "STANDIN_FINISH=" + finish), dir_ + "/wait.log");
  ASSERT_TRUE(WaitFor(15s, [&] {
    return AllRunning({"learner-0", "actor-0", "actor-1"});
  })) << ReadFile(dir_ + "/wait.log");
  EXPECT_TRUE(Alive(launch));  // still in the foreground
  std::ofstream(finish) << "done";
  EXPECT_EQ(WaitExit(launch, 30s), 0) << ReadFile(dir_ + "/wait.log");
  EXPECT_EQ(Proc("learner-0")["state"], "exited");
  EXPECT_EQ(Proc("actor-0")["state"], "stopped");
  EXPECT_NE(ReadFile(dir_ + "/wait.log").find("the learner finished"), std::string::npos);
  EXPECT_TRUE(ProcessesMentioning(dir_).empty());
}

TEST_F(LaunchTest, CtrlCStopsEverything) {
  const pid_t launch = Spawn(Lift(LaunchArgs("--actors 2 --wait")), dir_ + "/wait.log");
  ASSERT_TRUE(WaitFor(15s, [&] {
    return AllRunning({"proposer-0", "learner-0", "actor-1"});
  })) << ReadFile(dir_ + "/wait.log");
  std::vector<pid_t> children = {Pid("proposer-0"), Pid("reward-0"), Pid("learner-0"), Pid("actor-0"), Pid("actor-1")};
  Interrupt(launch);
  EXPECT_EQ(WaitExit(launch, 30s), 130) << ReadFile(dir_ + "/wait.log");
  for (pid_t p : children) EXPECT_FALSE(Alive(p)) << p;
  // Ended by SIGTERM, cleanly (the stand-ins exit 0 on it), never restarted.
  EXPECT_EQ(Proc("actor-0")["last_exit"], "0");
  EXPECT_EQ(Proc("actor-0")["restarts"], "0");
  EXPECT_TRUE(ProcessesMentioning(dir_).empty());
}

TEST_F(LaunchTest, BadConfigExitIsNotRetriedAndStopsTheRun) {
  const pid_t launch = Spawn(Lift(LaunchArgs("--actors 1 --wait"), "STANDIN_ACTOR_EXIT=2"), dir_ + "/wait.log");
  EXPECT_EQ(WaitExit(launch, 30s), 2) << ReadFile(dir_ + "/wait.log");
  EXPECT_EQ(Proc("actor-0")["state"], "failed");
  EXPECT_EQ(Proc("actor-0")["restarts"], "0");
  EXPECT_NE(ReadFile(LaunchDir() + "/supervisor.log").find("actor-0 exited 2"), std::string::npos);
  EXPECT_TRUE(ProcessesMentioning(dir_).empty());
}

TEST_F(LaunchTest, StopKillsWhatIgnoresSigterm) {
  ShellResult launch = Shell(Lift(LaunchArgs("--actors 1 --stop-timeout 2"), "STANDIN_REWARD_IGNORE_TERM=1"));
  ASSERT_EQ(launch.rc, 0) << launch.out;
  ASSERT_TRUE(WaitFor(15s, [&] { return AllRunning({"reward-0", "actor-0"}); }));
  const pid_t reward = Pid("reward-0");
  const auto t0 = Clock::now();
  ShellResult stop = Shell(Lift("stop --run-id " + run_id_));
  EXPECT_EQ(stop.rc, 0) << stop.out;
  EXPECT_LT(Clock::now() - t0, 15s);
  EXPECT_FALSE(Alive(reward));
  EXPECT_EQ(Proc("reward-0")["state"], "killed");
  EXPECT_EQ(Proc("actor-0")["state"], "stopped");
  EXPECT_NE(ReadFile(LaunchDir() + "/supervisor.log").find("reward-0 did not stop within 2s: SIGKILL"),
            std::string::npos);
}

TEST_F(LaunchTest, ActorOnlyLaunchOnAnExtraMachine) {
  ShellResult launch = Shell(Lift(LaunchArgs("--role actor --actors 2 --first-id 4")));
  ASSERT_EQ(launch.rc, 0) << launch.out;
  const std::string dir = dir_ + "/runs/" + run_id_ + "/launch/" + run_id_ + ".actor-4/procs/";
  ASSERT_TRUE(WaitFor(15s, [&] {
    return ReadKv(dir + "actor-4")["state"] == "running" && ReadKv(dir + "actor-5")["state"] == "running";
  }));
  EXPECT_FALSE(Exists(dir + "learner-0"));
  EXPECT_FALSE(Exists(dir + "actor-3"));
  EXPECT_FALSE(Exists(dir + "actor-6"));
  const std::string log = ReadFile(dir_ + "/runs/" + run_id_ + "/logs/actor-5.log");
  EXPECT_NE(log.find("--id 5"), std::string::npos) << log;
  EXPECT_EQ(log.find("num_actors=2"), std::string::npos) << log;  // the run's total is not local
  EXPECT_EQ(Shell(Lift("stop --run-id " + run_id_)).rc, 0);
  EXPECT_TRUE(ProcessesMentioning(dir_).empty());
}

TEST_F(LaunchTest, RejectsBadArguments) {
  EXPECT_EQ(Shell(Lift("launch --run-id x")).rc, 2);  // no --config
  EXPECT_EQ(Shell(Lift(LaunchArgs("--actors many"))).rc, 2);
  EXPECT_EQ(Shell(Lift(LaunchArgs("--role janitor"))).rc, 2);
  EXPECT_EQ(Shell(Lift(LaunchArgs("--set no_such_field=1"))).rc, 2);  // checked by the schema
  EXPECT_EQ(Shell(Lift("launch --config " + config_ + " --run-id 'bad id'")).rc, 2);
  EXPECT_EQ(Shell(Lift("stop --run-id nothing-" + run_id_)).rc, 2);
}

// The real binaries, the tiny config: a SIGKILLed actor comes back and
// keeps running; stop ends every process with a clean exit.
TEST_F(LaunchTest, RealBinariesRestartAndStopCleanly) {
  for (const char* b : {"lift-proposer", "lift-reward", "lift-learner", "lift-actor", "lift-vlm"}) {
    if (!Exists(bin_ + "/" + b)) GTEST_SKIP() << bin_ << "/" << b << " is not built";
  }
  const std::string vlm = dir_ + "/vlm.pt";
  ShellResult train =
      Shell("cd " + dir_ + " && timeout 120 " + bin_ + "/lift-vlm --config " + config_ + " train --out " + vlm);
  ASSERT_EQ(train.rc, 0) << train.out.substr(train.out.size() > 3000 ? train.out.size() - 3000 : 0);
  const std::string real = "launch --config " + config_ + " --run-id " + run_id_ + " --set reward.model_path=" + vlm +
                           " --actors 2 --stop-timeout 20" +
                           // Tiny iterations take a fraction of a second: keep the
                           // learner running until the test stops the run.
                           " --set learner.iterations=100000";
  ShellResult launch = Shell(Lift(real));
  ASSERT_EQ(launch.rc, 0) << launch.out;
  const std::vector<std::string> names = {"proposer-0", "reward-0", "learner-0", "actor-0", "actor-1"};
  ASSERT_TRUE(WaitFor(20s, [&] { return AllRunning(names); })) << ReadFile(LaunchDir() + "/supervisor.log");
  std::this_thread::sleep_for(5s);  // past startup
  ASSERT_TRUE(AllRunning(names)) << ReadFile(LaunchDir() + "/supervisor.log");
  const pid_t actor1 = Pid("actor-1");
  ASSERT_EQ(kill(actor1, SIGKILL), 0);
  ASSERT_TRUE(WaitFor(20s, [&] {
    return Proc("actor-1")["restarts"] == "1" && Alive(Pid("actor-1")) && Pid("actor-1") != actor1;
  })) << ReadFile(LaunchDir() + "/supervisor.log");
  std::this_thread::sleep_for(5s);  // the new incarnation stays up
  EXPECT_TRUE(AllRunning(names)) << ReadFile(LaunchDir() + "/supervisor.log");
  ShellResult stop = Shell(Lift("stop --run-id " + run_id_ + " --timeout 40"));
  EXPECT_EQ(stop.rc, 0) << stop.out;
  for (const auto& n : names) {
    EXPECT_EQ(Proc(n)["state"], "stopped") << n << "\n" << ReadFile(LaunchDir() + "/supervisor.log");
    EXPECT_EQ(Proc(n)["last_exit"], "0") << n << " did not exit cleanly on SIGTERM";
  }
  EXPECT_TRUE(ProcessesMentioning(dir_).empty());
}

}  // namespace
