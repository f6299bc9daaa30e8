// lift-reward-load: load generator and reward sink for the reward server's
// benchmark and tests (docs/reward.md, docs/benchmarks.md).
//   publish: lift-reward-load --config F publish --actor-id A --envs E --segments N
//            [--steps T] [--rate SEG_PER_S] [--shard K] [--task-id X --instruction TEXT]
//   sink:    lift-reward-load --config F sink --expect N [--timeout S]
// Both print one JSON line with their counts when done.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <set>
#include <thread>

#include "lift/common/cli.h"
#include "lift/common/logging.h"
#include "lift/dds/endpoint.h"
#include "lift/dds/participant.h"
#include "lift/dds/seq.h"
#include "lift/dds/validating_reader.h"
#include "lift/reward/synthetic.h"
#include "run_config.pb.h"

namespace {
using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
}  // namespace

int main(int argc, char** argv) {
  return lift::RunMain("reward-load", [&]() -> int {
    CLI::App app{"lift-reward-load: synthetic trajectory publisher and reward sink"};
    app.require_subcommand(1);
    lift::CommonFlags flags;
    lift::AddCommonFlags(app, &flags);
    auto* pub = app.add_subcommand("publish", "publish synthetic trajectory segments");
    uint32_t actor_id = 0, envs = 4, shard = 0;
    int segments = 100, steps = 50;
    double rate = 0, wait_s = 30;
    std::string task_id = "bench/0", instruction = "kill a zombie";
    pub->add_option("--actor-id", actor_id, "actor id of the segments");
    pub->add_option("--envs", envs, "environments (segments round-robin over env ids)");
    pub->add_option("--segments", segments, "segments in total");
    pub->add_option("--steps", steps, "steps per segment (T)");
    pub->add_option("--rate", rate, "segments per second (0: as fast as back-pressure allows)");
    pub->add_option("--shard", shard, "reward shard partition to publish into");
    pub->add_option("--task-id", task_id, "task id of the segments");
    pub->add_option("--instruction", instruction, "publish this Task (empty: publish none)");
    pub->add_option("--wait-readers", wait_s, "seconds to wait for a reward server to match");
    auto* sink = app.add_subcommand("sink", "count rewards of every shard");
    int expect = 0;
    double timeout_s = 60;
    sink->add_option("--expect", expect, "stop after this many distinct rewards")->required();
    sink->add_option("--timeout", timeout_s, "give up after this many seconds");
    LIFT_PARSE_CLI(app, argc, argv);
    lift::config::RunConfig cfg;
    lift::LoadRunConfig(flags, &cfg);
    lift::InitLogging({"reward-load", flags.id, flags.log_level, ""});
    auto pp = lift::dds::MakeParticipant({cfg.dds().domain(), cfg.dds().cyclone_config()});
    const std::string run = cfg.run_id();

    if (*pub) {
      lift::dds::Writer<lift_msgs_Trajectory> writer(pp, lift::dds::ShardPartition(run, shard));
      std::unique_ptr<lift::dds::Writer<lift_msgs_Task>> tasks;
      if (!instruction.empty()) {
        tasks = std::make_unique<lift::dds::Writer<lift_msgs_Task>>(pp, lift::dds::RunPartition(run));
        auto t = lift::reward::MakeTask(run, task_id, instruction);
        lift::Status s = tasks->Write(t.msg);
        if (!s.ok()) throw std::runtime_error("Task write: " + s.ToString());
      }
      lift::Status m = writer.WaitForReaders(1, std::chrono::milliseconds(static_cast<int64_t>(wait_s * 1000)));
      if (!m.ok()) throw std::runtime_error("no reward server matched: " + m.ToString());
      // A small pool of distinct segments, re-keyed per write (content does
      // not matter for throughput, generating it would).
      std::vector<lift::reward::OwnedTrajectory> pool;
      for (int i = 0; i < 8; ++i) {
        lift::reward::SyntheticSegment s;
        s.run_id = run;
        s.task_id = task_id;
        s.num_steps = steps;
        s.window = static_cast<int>(cfg.reward().window());
        s.height = static_cast<int>(cfg.reward().architecture().frame_height());
        s.width = static_cast<int>(cfg.reward().architecture().frame_width());
        s.pixel_seed = actor_id * 1000 + i;
        pool.push_back(lift::reward::MakeSyntheticTrajectory(s));
      }
      const auto t0 = Clock::now();
      int written = 0, timeouts = 0;
      std::vector<uint64_t> seq(envs, 0);
      for (int i = 0; i < segments; ++i) {
        if (rate > 0) {
          const auto due = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(i / rate));
          std::this_thread::sleep_until(due);
        }
        auto& t = pool[i % pool.size()];
        const uint32_t env = static_cast<uint32_t>(i) % envs;
        t.msg.actor_id = actor_id;
        t.msg.env_id = env;
        t.msg.seq = seq[env]++;
        t.msg.episode_id = t.msg.seq;
        lift::Status s = writer.WriteWithRetry(t.msg, std::chrono::seconds(30));
        if (s.ok()) {
          ++written;
        } else {
          ++timeouts;
          lift::Log()->warn("segment {} not written: {}", i, s.ToString());
        }
      }
      lift::Status acks = writer.WaitForAcks(std::chrono::seconds(30));
      const double secs = Since(t0);
      std::printf(
          "{\"role\":\"publish\",\"actor_id\":%u,\"written\":%d,\"not_written\":%d,\"seconds\":%.3f,"
          "\"segments_per_s\":%.1f,\"acked\":%s}\n",
          actor_id, written, timeouts, secs, written / std::max(secs, 1e-9), acks.ok() ? "true" : "false");
      return timeouts == 0 ? 0 : 1;
    }

    lift::dds::ValidatingReaderOptions ro;
    ro.run_id = run;
    lift::dds::ValidatingReader<lift_msgs_Reward> reader(pp, lift::dds::AllShardsPattern(run), ro);
    std::set<std::tuple<uint32_t, uint32_t, uint64_t, uint64_t>> seen;
    std::map<uint32_t, int> per_server;
    uint64_t steps_seen = 0;
    int duplicates = 0;
    const auto t0 = Clock::now();
    Clock::time_point first{}, last{};
    while (static_cast<int>(seen.size()) < expect && Since(t0) < timeout_s) {
      auto n = reader.Take(
          [&](const lift_msgs_Reward& r, const dds_sample_info_t&) {
            if (!seen.insert({r.actor_id, r.env_id, r.incarnation, r.seq}).second) {
              ++duplicates;
              return;
            }
            if (seen.size() == 1) first = Clock::now();
            last = Clock::now();
            per_server[r.reward_server_id]++;
            steps_seen += r.scores._length;
          },
          std::chrono::milliseconds(200), 256);
      if (!n.ok()) throw std::runtime_error("taking rewards: " + n.status().ToString());
    }
    const double span = std::chrono::duration<double>(last - first).count();
    std::printf(
        "{\"role\":\"sink\",\"rewards\":%zu,\"duplicates\":%d,\"steps\":%llu,\"span_s\":%.3f,"
        "\"steps_per_s\":%.1f,\"per_server\":{",
        seen.size(), duplicates, static_cast<unsigned long long>(steps_seen), span, span > 0 ? steps_seen / span : 0.0);
    bool comma = false;
    for (const auto& [k, v] : per_server) {
      std::printf("%s\"%u\":%d", comma ? "," : "", k, v);
      comma = true;
    }
    std::printf("},\"dropped\":%llu}\n", static_cast<unsigned long long>(reader.dropped()));
    return static_cast<int>(seen.size()) >= expect ? 0 : 1;
  });
}
