// The five-process training loop on loopback: proposer, reward server,
// learner and 2 actors, real binaries from LIFT_BIN_DIR, a tiny config
// (deploy/configs/tiny.textproto), its own run id and run directory.
//
// Checks: policy versions advance; every segment the learner received is
// used, dropped with a reason, or still pending (each metrics row); the
// learner killed with SIGKILL resumes from its checkpoint with the same
// version counter and keeps training; poisoned samples of every kind are
// dropped and counted while the run goes on.
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <numeric>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "lift/actors/segment_ledger.h"
#include "lift/testing/process.h"
#include "lift/testing/run_checks.h"

namespace {

using Clock = std::chrono::steady_clock;

using lift::testing::Child;
using lift::testing::Env;
using lift::testing::ReadFile;
using lift::testing::Tail;

using lift::testing::ExpectEveryStepOnce;
using lift::testing::ExpectRowsBalance;
using lift::testing::ReadMetricsCsv;

// policy_version of the latest checkpoint's manifest, -1 when none.
long LatestCheckpointVersion(const std::string& dir) {
  std::string latest = ReadFile(dir + "/latest");
  while (!latest.empty() && (latest.back() == '\n' || latest.back() == ' ')) latest.pop_back();
  if (latest.empty()) return -1;
  const std::string m = ReadFile(dir + "/" + latest + "/manifest.textproto");
  const size_t at = m.find("policy_version:");
  if (at == std::string::npos) return -1;
  return std::atol(m.c_str() + at + std::strlen("policy_version:"));
}

class TrainingE2e : public ::testing::Test {
 protected:
  void SetUp() override {
    bin_ = Env("LIFT_BIN_DIR");
    src_ = Env("LIFT_SOURCE_DIR");
    ASSERT_FALSE(bin_.empty()) << "LIFT_BIN_DIR not set (run through ctest)";
    for (const char* b : {"lift-proposer", "lift-reward", "lift-learner", "lift-actor", "lift-vlm", "lift-dds-probe"}) {
      ASSERT_EQ(access((bin_ + "/" + b).c_str(), X_OK), 0) << bin_ << "/" << b << " missing";
    }
    run_id_ = "e2e" + std::to_string(getpid());
    const std::string tmp = Env("TMPDIR").empty() ? "/tmp" : Env("TMPDIR");
    root_ = tmp + "/lift_e2e_" + std::to_string(getpid());
    run_dir_ = root_ + "/run";
    ASSERT_EQ(std::system(("rm -rf '" + root_ + "' && mkdir -p '" + run_dir_ + "'").c_str()), 0);
    config_ = src_ + "/deploy/configs/tiny.textproto";
    sets_ = {"--set", "run_id=" + run_id_,
             "--set", "run_dir=" + run_dir_,
             "--set", "reward.model_path=" + root_ + "/vlm.pt"};
  }
  void TearDown() override {
    if (HasFailure()) {
      for (const char* name : {"vlm", "compose", "vae", "proposer", "reward", "learner", "learner2", "actor0", "actor1",
                               "actor0-twin", "reward-twin", "probe-trajectory", "probe-reward", "probe-task_embedding",
                               "probe-weights", "probe-model"}) {
        extra_logs_.push_back(name);
      }
      for (const std::string& name : extra_logs_) {
        const std::string log = root_ + "/" + name + ".log";
        if (access(log.c_str(), R_OK) == 0) {
          std::fprintf(stderr, "==== %s ====\n%s\n", log.c_str(), Tail(log).c_str());
        }
      }
    } else {
      std::system(("rm -rf '" + root_ + "'").c_str());
    }
  }
  std::vector<std::string> Args(const std::string& binary, std::vector<std::string> extra) {
    std::vector<std::string> a = {bin_ + "/" + binary, "--config", config_};
    a.insert(a.end(), sets_.begin(), sets_.end());
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  std::unique_ptr<Child> Start(const std::string& name, const std::string& binary, std::vector<std::string> extra) {
    return std::make_unique<Child>(name, Args(binary, std::move(extra)), root_ + "/" + name + ".log");
  }
  // The five processes of a run, the learner with learner.iterations = N.
  struct System {
    std::unique_ptr<Child> proposer, reward, learner, actor0, actor1;
    std::vector<Child*> peers() const { return {proposer.get(), reward.get(), actor0.get(), actor1.get()}; }
    std::vector<Child*> all() const {
      return {proposer.get(), reward.get(), learner.get(), actor0.get(), actor1.get()};
    }
    // SIGTERM to all but the learner: each exits 0.
    void StopPeers() const {
      for (Child* c : {actor0.get(), actor1.get(), reward.get(), proposer.get()}) {
        EXPECT_TRUE(c->Stop(SIGTERM, std::chrono::seconds(15))) << c->name() << " ignored SIGTERM";
        EXPECT_EQ(c->ExitCode(), 0) << c->name();
      }
    }
  };
  System StartSystem(uint64_t iterations) {
    System s;
    s.proposer = Start("proposer", "lift-proposer", {});
    s.reward = Start("reward", "lift-reward", {"--id", "0"});
    s.learner = Start("learner", "lift-learner", {"--set", "learner.iterations=" + std::to_string(iterations)});
    s.actor0 = Start("actor0", "lift-actor", {"--id", "0"});
    s.actor1 = Start("actor1", "lift-actor", {"--id", "1"});
    return s;
  }
  // A tiny randomly initialised video-text model (the config sizes it) at
  // reward.model_path: these tests check the plumbing, not learning.
  void InitRewardModel() {
    Child vlm("vlm", Args("lift-vlm", {"init", "--out", root_ + "/vlm.pt"}), root_ + "/vlm.log");
    ASSERT_TRUE(WaitUntil("lift-vlm init", std::chrono::seconds(60), [&] { return !vlm.Running(); }, {}));
    ASSERT_EQ(vlm.ExitCode(), 0);
  }
  // Waits until pred() or the deadline; fails the test naming `what`.
  template <typename Pred>
  bool WaitUntil(const std::string& what, std::chrono::seconds deadline, Pred pred,
                 const std::vector<Child*>& must_run) {
    const auto until = Clock::now() + deadline;
    while (Clock::now() < until) {
      if (pred()) return true;
      for (Child* c : must_run) {
        if (!c->Running()) {
          ADD_FAILURE() << c->name() << " exited (code " << c->ExitCode() << ") while waiting for " << what;
          return false;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    ADD_FAILURE() << "timed out after " << deadline.count() << " s waiting for " << what;
    return false;
  }

  std::string bin_, src_, run_id_, root_, run_dir_, config_;
  std::vector<std::string> sets_;
  std::vector<std::string> extra_logs_;  // printed with the fixed ones when a test fails
};

TEST_F(TrainingE2e, FiveProcessesTrainAndTheLearnerResumes) {
  ASSERT_NO_FATAL_FAILURE(InitRewardModel());
  const std::string csv = run_dir_ + "/metrics/learner.csv";
  const std::string checkpoints = run_dir_ + "/checkpoints";

  auto proposer = Start("proposer", "lift-proposer", {});
  auto reward = Start("reward", "lift-reward", {"--id", "0"});
  // Iterations of the tiny config take well under a second: the first
  // learner gets more than it can finish before it is killed, the resumed
  // one exactly two more than its checkpoint.
  auto learner = Start("learner", "lift-learner", {"--set", "learner.iterations=100000"});
  auto actor0 = Start("actor0", "lift-actor", {"--id", "0"});
  auto actor1 = Start("actor1", "lift-actor", {"--id", "1"});
  std::vector<Child*> all = {proposer.get(), reward.get(), learner.get(), actor0.get(), actor1.get()};

  // 1. Versions advance.
  ASSERT_TRUE(WaitUntil(
      "2 learner iterations", std::chrono::seconds(100), [&] { return ReadMetricsCsv(csv).size() >= 2; }, all));
  ASSERT_TRUE(WaitUntil(
      "a checkpoint", std::chrono::seconds(20), [&] { return LatestCheckpointVersion(checkpoints) >= 2; }, all));

  // 2. Kill the learner hard, restart with --resume.
  ASSERT_TRUE(learner->Stop(SIGKILL, std::chrono::seconds(10)));
  const long resumed_from = LatestCheckpointVersion(checkpoints);
  ASSERT_GE(resumed_from, 2);
  // The first learner may have logged an iteration it did not checkpoint;
  // the resumed one drops such rows and re-does the iterations, so the CSV
  // ends with one row per iteration: the checkpoint's, then two more.
  const size_t rows_before = static_cast<size_t>(resumed_from);
  ASSERT_GE(ReadMetricsCsv(csv).size(), rows_before);
  auto learner2 = Start("learner2", "lift-learner",
                        {"--resume", "--set", "learner.iterations=" + std::to_string(resumed_from + 2)});
  all[2] = learner2.get();
  ASSERT_TRUE(WaitUntil("2 iterations after --resume", std::chrono::seconds(100),
                        [&] { return ReadMetricsCsv(csv).size() >= rows_before + 2; },
                        {proposer.get(), reward.get(), actor0.get(), actor1.get()}));
  ASSERT_TRUE(
      WaitUntil("the resumed learner to finish", std::chrono::seconds(60), [&] { return !learner2->Running(); }, {}));
  EXPECT_EQ(learner2->ExitCode(), 0);

  for (Child* c : {actor0.get(), actor1.get(), reward.get(), proposer.get()}) {
    EXPECT_TRUE(c->Stop(SIGTERM, std::chrono::seconds(15))) << c->name() << " ignored SIGTERM";
    EXPECT_EQ(c->ExitCode(), 0) << c->name();
  }

  const auto rows = ReadMetricsCsv(csv);
  ASSERT_EQ(rows.size(), rows_before + 2);
  // Versions: strictly increasing within each learner process, and the
  // resumed one continues from its checkpoint's version.
  for (size_t i = 1; i < rows_before; ++i) {
    EXPECT_EQ(rows[i].at("policy_version"), rows[i - 1].at("policy_version") + 1);
  }
  EXPECT_EQ(rows[rows_before].at("policy_version"), resumed_from + 1);
  EXPECT_EQ(rows[rows_before].at("step"), resumed_from + 1);
  for (size_t i = rows_before + 1; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].at("policy_version"), rows[i - 1].at("policy_version") + 1);
  }
  EXPECT_EQ(rows.back().at("policy_version"), resumed_from + 2);
  // Accounting: every received segment is used, dropped with a reason, or pending.
  EXPECT_GT(ExpectRowsBalance(rows), 0);
  for (const auto& row : rows) EXPECT_GT(row.at("episode/count"), 0) << "at step " << row.at("step");
  // Tiny: 4 training tasks (2 setups x 2 seeds), one episode each per iteration.
  EXPECT_EQ(rows.back().at("episode/count"), 4);
  // learner.prepare_ahead: the episodes of the first actor to finish are
  // prepared while the other acts (never more than the batch).
  double prepared_ahead = 0;
  for (const auto& row : rows) {
    EXPECT_LE(row.at("ppo/prepared_ahead"), row.at("episode/count")) << "at step " << row.at("step");
    prepared_ahead += row.at("ppo/prepared_ahead");
  }
  EXPECT_GT(prepared_ahead, 0) << "no episode was prepared while the actors acted";
}

TEST_F(TrainingE2e, RoundsAheadActDuringTheUpdateAndTheRunStillAddsUp) {
  // learner.sync_rounds_ahead = 1: the actors act the next round while the
  // learner updates; every episode lags at most one version and the
  // accounting still balances. Niced actors and reward server, as the
  // launch would set them on a machine shared with the learner.
  ASSERT_NO_FATAL_FAILURE(InitRewardModel());
  for (const char* set : {"learner.sync_rounds_ahead=1", "actor.niceness=3", "reward.server.niceness=3"}) {
    sets_.insert(sets_.end(), {"--set", set});
  }
  const std::string csv = run_dir_ + "/metrics/learner.csv";
  const System sys = StartSystem(6);
  ASSERT_TRUE(WaitUntil(
      "6 iterations with rounds ahead", std::chrono::seconds(120), [&] { return !sys.learner->Running(); },
      sys.peers()));
  EXPECT_EQ(sys.learner->ExitCode(), 0);
  sys.StopPeers();
  const auto rows = ReadMetricsCsv(csv);
  ASSERT_EQ(rows.size(), 6u);
  EXPECT_GT(ExpectRowsBalance(rows), 0);
  for (const auto& row : rows) {
    EXPECT_EQ(row.at("episode/count"), 4) << "at step " << row.at("step");
    EXPECT_LE(row.at("policy_lag/max"), 1) << "at step " << row.at("step");
  }
  const std::string log = ReadFile(root_ + "/actor0.log");
  EXPECT_NE(log.find("niceness 3"), std::string::npos);
}

TEST_F(TrainingE2e, PoisonedSamplesAreDroppedAndTheRunGoesOn) {
  // Every poison kind lift-dds-probe knows, written by a separate process
  // into a running system: each is dropped and counted, versions keep
  // advancing, no process exits, no update is rolled back.
  ASSERT_NO_FATAL_FAILURE(InitRewardModel());
  const std::string csv = run_dir_ + "/metrics/learner.csv";
  auto proposer = Start("proposer", "lift-proposer", {});
  auto reward = Start("reward", "lift-reward", {"--id", "0"});
  auto learner = Start("learner", "lift-learner", {"--set", "learner.iterations=100000"});
  auto actor0 = Start("actor0", "lift-actor", {"--id", "0"});
  auto actor1 = Start("actor1", "lift-actor", {"--id", "1"});
  const std::vector<Child*> all = {proposer.get(), reward.get(), learner.get(), actor0.get(), actor1.get()};
  ASSERT_TRUE(WaitUntil(
      "2 learner iterations", std::chrono::seconds(100), [&] { return ReadMetricsCsv(csv).size() >= 2; }, all));

  struct Poison {
    std::string topic;
    std::vector<std::string> kinds;
  };
  const std::vector<Poison> poisons = {
      {"trajectory", {"frames", "actions", "nan_bootstrap", "huge_value", "positive_log_prob"}},
      {"reward", {"nan_score", "huge_score"}},
      {"task_embedding", {"nan_embedding"}},
      {"weights", {"overflow_shape"}},  // a new learner incarnation (seed 999): actors would follow it
      {"model", {"overflow_shape"}},
  };
  for (const Poison& p : poisons) {
    std::vector<std::string> extra = {"pub",
                                      "--topic",
                                      p.topic,
                                      "--count",
                                      std::to_string(p.kinds.size()),
                                      "--seed",
                                      "999",
                                      "--wait-readers",
                                      "1",
                                      "--wait-s",
                                      "30",
                                      "--settle-ms",
                                      "500",
                                      "--acks-s",
                                      "10"};
    for (size_t i = 0; i < p.kinds.size(); ++i) {
      extra.push_back("--corrupt");
      extra.push_back(std::to_string(i) + "=" + p.kinds[i]);
    }
    Child probe("probe-" + p.topic, Args("lift-dds-probe", extra), root_ + "/probe-" + p.topic + ".log");
    ASSERT_TRUE(WaitUntil(
        "the " + p.topic + " poison probe", std::chrono::seconds(60), [&] { return !probe.Running(); }, all));
    ASSERT_EQ(probe.ExitCode(), 0) << Tail(probe.log());
  }
  const size_t rows_after_poison = ReadMetricsCsv(csv).size();
  ASSERT_TRUE(WaitUntil(
      "3 iterations after the poison", std::chrono::seconds(100),
      [&] { return ReadMetricsCsv(csv).size() >= rows_after_poison + 3; }, all));
  for (Child* c : all) EXPECT_TRUE(c->Running()) << c->name() << " exited";

  const auto rows = ReadMetricsCsv(csv);
  for (size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].at("policy_version"), rows[i - 1].at("policy_version") + 1);
  }
  for (const auto& row : rows) EXPECT_EQ(row.at("ppo/rolled_back"), 0) << "at step " << row.at("step");
  const auto& last = rows.back();
  EXPECT_GE(last.at("dropped/bad_size"), 2) << "frames, actions";
  EXPECT_GE(last.at("dropped/bad_value"), 3) << "nan_bootstrap, huge_value, positive_log_prob";
  EXPECT_GE(last.at("ignored/bad_reward"), 2);
  EXPECT_GE(last.at("ignored/bad_embedding"), 1);
  EXPECT_EQ(last.at("segments/received"),
            last.at("segments/used") + last.at("segments/dropped") + last.at("segments/pending"));
  // The actors refused the forged Weights and Model (their shapes overflow)
  // and kept following the learner.
  for (Child* actor : {actor0.get(), actor1.get()}) {
    const std::string log = actor->LogText();
    EXPECT_NE(log.find("overflows"), std::string::npos) << actor->name() << ": no refused blob in its log";
  }
  for (Child* c : {actor0.get(), actor1.get(), learner.get(), reward.get(), proposer.get()}) {
    EXPECT_TRUE(c->Stop(SIGTERM, std::chrono::seconds(15))) << c->name() << " ignored SIGTERM";
    EXPECT_EQ(c->ExitCode(), 0) << c->name();
  }
}

TEST_F(TrainingE2e, AnActorStopsCleanlyWhileWaitingForTheLearner) {
  // Alone, the actor waits for the Model (bounded by dds.startup_deadline_s);
  // a SIGTERM meanwhile is a clean stop: exit 0, nothing reported as failed.
  auto actor = Start("actor0", "lift-actor", {"--id", "0"});
  ASSERT_TRUE(WaitUntil("the actor waiting for the Model", std::chrono::seconds(60),
                        [&] { return actor->LogText().find("waiting for Model") != std::string::npos; },
                        {actor.get()}));
  ASSERT_TRUE(actor->Stop(SIGTERM, std::chrono::seconds(15))) << "the actor ignored SIGTERM";
  EXPECT_EQ(actor->ExitCode(), 0) << Tail(actor->log());
}

// Chaos: a seeded schedule SIGKILLs random roles at random iterations while
// the tiny run trains, and this test is the supervisor: it restarts each at
// once (the learner with --resume). Afterwards the learner ends its
// iterations with exit 0; the metrics CSV holds every step exactly once, in
// order; every row's accounting holds; and each row's policy version is its
// step, so no version went back past the checkpoint a learner resumed from.
// LIFT_CHAOS_SEED picks another schedule.
// The accounting across kills (docs/reliability.md): the final learner's
// stream table (learner-streams.csv) against the actors' segment ledgers
// (lift/actors/segment_ledger.h). Per stream the learner saw: it never saw
// a seq the actor did not build, and what the actor built after the last
// one it saw (in flight at a kill, or after the learner stopped) is at most
// `tail_bound`; over all streams, received + gaps + before first = the
// streams' spans, as the learner counted them.
struct StreamCheck {
  int streams = 0, unseen_incarnations = 0;
  uint64_t max_tail = 0, tail_sum = 0;
};
StreamCheck ExpectStreamsMatchLedgers(const std::string& metrics_dir, const lift::testing::LearnerTotals& totals,
                                      uint64_t tail_bound) {
  StreamCheck c;
  std::map<std::pair<uint32_t, uint64_t>, lift::actors::Ledger> ledgers;
  for (const auto& entry : std::filesystem::directory_iterator(metrics_dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("actor-", 0) != 0 || entry.path().extension() != ".segments") continue;
    auto parsed = lift::actors::ParseLedger(ReadFile(entry.path().string()));
    EXPECT_TRUE(parsed.ok()) << name << ": " << parsed.status().ToString();
    if (parsed.ok()) ledgers[{parsed->actor_id, parsed->incarnation}] = *parsed;
  }
  std::istringstream csv(ReadFile(metrics_dir + "/learner-streams.csv"));
  std::string line;
  EXPECT_TRUE(std::getline(csv, line)) << "no learner-streams.csv in " << metrics_dir;
  std::set<std::pair<uint32_t, uint64_t>> seen;
  uint64_t received = 0, spans = 0;
  while (std::getline(csv, line)) {
    std::istringstream row(line);
    std::string actor, env, incarnation, first, last, n;
    if (!std::getline(row, actor, ',') || !std::getline(row, env, ',') || !std::getline(row, incarnation, ',') ||
        !std::getline(row, first, ',') || !std::getline(row, last, ',') || !std::getline(row, n)) {
      ADD_FAILURE() << "learner-streams.csv: bad line '" << line << "'";
      continue;
    }
    const std::pair<uint32_t, uint64_t> key{static_cast<uint32_t>(std::stoul(actor)),
                                            std::stoull(incarnation, nullptr, 16)};
    const uint64_t last_seq = std::stoull(last);
    received += std::stoull(n);
    spans += last_seq + 1;
    ++c.streams;
    seen.insert(key);
    const auto it = ledgers.find(key);
    if (it == ledgers.end()) {
      ADD_FAILURE() << "stream actor " << actor << " incarnation " << incarnation << ": no ledger";
      continue;
    }
    const size_t e = std::stoul(env);
    if (e >= it->second.envs.size()) {
      ADD_FAILURE() << "stream actor " << actor << " env " << env << ": not in its ledger";
      continue;
    }
    const uint64_t built = it->second.envs[e].built;
    EXPECT_GE(built, last_seq + 1) << "actor " << actor << " env " << env << ": the learner saw seq " << last_seq
                                   << " of " << built << " built";
    const uint64_t tail = built > last_seq + 1 ? built - (last_seq + 1) : 0;
    EXPECT_LE(tail, tail_bound) << "actor " << actor << " env " << env << ": " << tail
                                << " segments built after the last one the learner saw";
    c.max_tail = std::max(c.max_tail, tail);
    c.tail_sum += tail;
  }
  for (const auto& [key, ledger] : ledgers) c.unseen_incarnations += seen.count(key) ? 0 : 1;
  EXPECT_EQ(static_cast<double>(received), totals.received) << "the stream table vs the closing line";
  EXPECT_EQ(static_cast<double>(received) + totals.seq_gaps + totals.before_first, static_cast<double>(spans))
      << "received + gaps + before first vs the streams' spans";
  return c;
}

TEST_F(TrainingE2e, RandomKillsOfAnyRoleAndTheRunStillAddsUp) {
  const std::string seed_text = Env("LIFT_CHAOS_SEED");
  const unsigned seed = seed_text.empty() ? 20261220u : static_cast<unsigned>(std::stoul(seed_text));
  std::mt19937 rng(seed);
  // Kills happen at random iterations (not times), so the schedule holds
  // however loaded the machine is: 8 distinct iterations in [3, 50].
  constexpr int kIterations = 60;
  constexpr int kKills = 8;
  std::vector<int> kill_at;
  {
    std::vector<int> all(48);
    std::iota(all.begin(), all.end(), 3);
    std::shuffle(all.begin(), all.end(), rng);
    kill_at.assign(all.begin(), all.begin() + kKills);
    std::sort(kill_at.begin(), kill_at.end());
  }
  ASSERT_NO_FATAL_FAILURE(InitRewardModel());
  const std::string csv = run_dir_ + "/metrics/learner.csv";
  const std::vector<std::string> roles = {"proposer", "reward", "learner", "actor0", "actor1"};
  std::map<std::string, std::unique_ptr<Child>> running;
  std::map<std::string, int> generation;
  auto start = [&](const std::string& role) {
    const int g = generation[role]++;
    const std::string name = g == 0 ? role : role + "." + std::to_string(g);
    extra_logs_.push_back(name);
    std::vector<std::string> extra = {"--set", "learner.iterations=" + std::to_string(kIterations)};
    if (role == "learner" && g > 0) extra.push_back("--resume");
    if (role == "reward") extra.insert(extra.end(), {"--id", "0"});
    if (role == "actor0") extra.insert(extra.end(), {"--id", "0"});
    if (role == "actor1") extra.insert(extra.end(), {"--id", "1"});
    const std::string binary = role == "reward"              ? "lift-reward"
                               : role.rfind("actor", 0) == 0 ? "lift-actor"
                                                             : "lift-" + role;
    running[role] = Start(name, binary, extra);
  };
  for (const auto& role : roles) start(role);
  auto all_running = [&] {
    std::vector<Child*> v;
    for (const auto& [name, child] : running) v.push_back(child.get());
    return v;
  };

  std::map<std::string, int> kills;
  for (int at : kill_at) {
    const std::string role = roles[std::uniform_int_distribution<size_t>(0, roles.size() - 1)(rng)];
    ASSERT_TRUE(WaitUntil(
        "iteration " + std::to_string(at), std::chrono::seconds(120),
        [&] { return ReadMetricsCsv(csv).size() >= static_cast<size_t>(at); }, all_running()));
    ASSERT_TRUE(running[role]->Stop(SIGKILL, std::chrono::seconds(10))) << role;
    ++kills[role];
    std::fprintf(stderr, "chaos (seed %u): killed %s at iteration %d\n", seed, role.c_str(), at);
    start(role);
  }
  std::vector<Child*> others;
  for (const auto& [name, child] : running) {
    if (name != "learner") others.push_back(child.get());
  }
  ASSERT_TRUE(WaitUntil(
      "the learner to finish its iterations", std::chrono::seconds(150), [&] { return !running["learner"]->Running(); },
      others));
  EXPECT_EQ(running["learner"]->ExitCode(), 0) << Tail(running["learner"]->log());
  for (Child* c : others) {
    EXPECT_TRUE(c->Stop(SIGTERM, std::chrono::seconds(15))) << c->name() << " ignored SIGTERM";
    EXPECT_EQ(c->ExitCode(), 0) << c->name() << ": " << Tail(c->log());
  }

  const auto rows = ReadMetricsCsv(csv);
  ASSERT_NO_FATAL_FAILURE(ExpectEveryStepOnce(rows, kIterations));
  EXPECT_GT(ExpectRowsBalance(rows), 0);
  // What every actor incarnation built against what the last learner saw:
  // a tail of at most two episodes' segments per stream (3 each).
  const auto totals = lift::testing::ParseLearnerTotals(running["learner"]->LogText());
  ASSERT_TRUE(totals.has_value()) << "no closing accounting line";
  const StreamCheck streams = ExpectStreamsMatchLedgers(run_dir_ + "/metrics", *totals, /*tail_bound=*/6);
  EXPECT_GT(streams.streams, 0);
  std::fprintf(stderr,
               "chaos (seed %u): %d streams checked against their ledgers, tails %llu in all (at most %llu), %d actor "
               "incarnations the last learner never saw\n",
               seed, streams.streams, static_cast<unsigned long long>(streams.tail_sum),
               static_cast<unsigned long long>(streams.max_tail), streams.unseen_incarnations);
}

// Two processes of one role and id in one run (two actors started with one
// --id, a second launch of the same run id) would drop each other's work:
// the one that starts second refuses with exit 2 and says why (it is never
// restarted); the first keeps running.
TEST_F(TrainingE2e, ATwinOfARunningProcessRefusesToStart) {
  ASSERT_NO_FATAL_FAILURE(InitRewardModel());
  auto learner = Start("learner", "lift-learner", {});
  auto actor = Start("actor0", "lift-actor", {"--id", "0"});
  auto reward = Start("reward", "lift-reward", {"--id", "0"});
  const std::vector<Child*> first = {learner.get(), actor.get(), reward.get()};
  ASSERT_TRUE(WaitUntil(
      "the first learner, actor and reward server past their twin check", std::chrono::seconds(90),
      [&] {
        for (Child* c : {learner.get(), actor.get(), reward.get()}) {
          if (c->LogText().find("twin check: no other") == std::string::npos) return false;
        }
        return true;
      },
      first));
  auto twin_actor = Start("actor0-twin", "lift-actor", {"--id", "0"});
  auto twin_learner = Start("learner2", "lift-learner", {"--resume"});
  auto twin_reward = Start("reward-twin", "lift-reward", {"--id", "0"});
  const std::vector<Child*> twins = {twin_actor.get(), twin_learner.get(), twin_reward.get()};
  ASSERT_TRUE(WaitUntil(
      "every twin to exit", std::chrono::seconds(60),
      [&] {
        for (Child* c : twins) {
          if (c->Running()) return false;
        }
        return true;
      },
      first));
  for (Child* c : twins) {
    EXPECT_EQ(c->ExitCode(), 2) << c->name() << ": " << Tail(c->log());
    EXPECT_NE(c->LogText().find("is already running"), std::string::npos) << c->name() << ": " << Tail(c->log());
  }
  for (Child* c : first) EXPECT_TRUE(c->Running()) << c->name() << " stopped: " << Tail(c->log());
  EXPECT_EQ(ReadFile(run_dir_ + "/checkpoints/latest"), "") << "the twin learner wrote a checkpoint";
}

// Every method preset of the paper's tables (deploy/configs/methods/, but
// `prior`, which trains nothing) composed over the tiny config: the whole
// system trains one iteration with it, and the APT presets' intrinsic
// reward is in the metrics.
class MethodPresetE2e : public TrainingE2e, public ::testing::WithParamInterface<std::string> {};

TEST_P(MethodPresetE2e, TheWholeSystemTrainsOneIteration) {
  const std::string method = GetParam();
  const std::string presets = src_ + "/deploy/configs/methods/";
  ASSERT_NO_FATAL_FAILURE(InitRewardModel());
  const std::string composed = root_ + "/" + method + ".textproto";
  const std::string vae = root_ + "/vae.blob";
  {
    Child compose("compose",
                  {bin_ + "/lift-eval",
                   "compose",
                   "--base",
                   config_,
                   "--method",
                   presets + method + ".textproto",
                   "--set",
                   "proposer.file.path=" + presets + "oracle_tasks.csv",
                   "--set",
                   "apt.vae_path=" + vae,
                   "--set",
                   "apt.vae.input_size=32",
                   "--set",
                   "apt.vae.base_channels=4",
                   "--set",
                   "apt.vae.latent_channels=4",
                   "--set",
                   "apt.vae.rollouts=2",
                   "--set",
                   "apt.vae.epochs=1",
                   "--out",
                   composed},
                  root_ + "/compose.log");
    ASSERT_TRUE(WaitUntil("lift-eval compose", std::chrono::seconds(30), [&] { return !compose.Running(); }, {}));
    ASSERT_EQ(compose.ExitCode(), 0) << Tail(compose.log());
  }
  config_ = composed;
  if (method == "apt") {
    Child train("vae", Args("lift-apt", {"train-vae", "--out", vae}), root_ + "/vae.log");
    ASSERT_TRUE(WaitUntil("lift-apt train-vae", std::chrono::seconds(120), [&] { return !train.Running(); }, {}));
    ASSERT_EQ(train.ExitCode(), 0) << Tail(train.log());
  }
  const std::string csv = run_dir_ + "/metrics/learner.csv";
  const System sys = StartSystem(1);
  ASSERT_TRUE(WaitUntil(
      "the learner to finish 1 iteration", std::chrono::seconds(150), [&] { return !sys.learner->Running(); },
      sys.peers()));
  EXPECT_EQ(sys.learner->ExitCode(), 0) << Tail(sys.learner->log());
  const auto rows = ReadMetricsCsv(csv);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].at("episode/count"), 4);  // one episode per tiny training task
  EXPECT_EQ(rows[0].count("apt/mean_reward"), method.rfind("apt", 0) == 0 ? 1u : 0u);
  sys.StopPeers();
}

INSTANTIATE_TEST_SUITE_P(Presets, MethodPresetE2e,
                         ::testing::Values("apt", "apt_vlm", "lift", "lift_oracle", "lift_no_stabilization",
                                           "lift_no_prior", "lift_softmax"));

}  // namespace
