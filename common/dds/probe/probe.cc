// lift-dds-probe: publishes or receives any lift topic with given sizes and
// prints one JSON line per event on stdout (logs go to stderr). The DDS
// integration tests drive it as a real separate process.
//
//   lift-dds-probe [--config F] [--set dds.domain=7] pub --topic weights --run r1
//       --count 3 --size 4000000 --wait-readers 1
//   lift-dds-probe sub --topic weights --run r1 --count 3 --timeout-s 20
//
// Events: {"event":"ready"}, {"event":"sent","index":i,"sample":{...}},
// {"event":"pre_done"}, {"event":"done"}, {"event":"sample","sample":{...}},
// {"event":"summary","received":n,"dropped":{...},"versions":[...]}.
// Exit: 0 ok, 1 DDS failure, 2 bad flags or config, 3 sub received fewer
// than --count samples within --timeout-s, or pub found no reader in time.
#include "probe.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <thread>

#include "lift/common/cli.h"
#include "lift/common/logging.h"
#include "lift/dds/endpoint.h"
#include "lift/dds/participant.h"
#include "lift/dds/validating_reader.h"
#include "probe_samples.h"
#include "run_config.pb.h"

namespace lift::dds::probe {
namespace {

using Clock = std::chrono::steady_clock;

struct ProbeOptions {
  std::string topic;
  std::string run_id;     // empty: run_id of the config
  std::string partition;  // empty: the topic's natural partition of the run
  // pub
  uint64_t count = 1;
  uint64_t pre_count = 0;
  size_t size = 1000;
  uint32_t keys = 0;  // 0: one instance per sample
  uint64_t seed = 1;
  uint64_t version_start = 1;
  int wait_readers = 0;
  double wait_s = 20;
  int settle_ms = 1000;
  std::vector<std::string> corrupt;  // "index=kind", see PoisonKinds
  double linger_s = 0;
  double rate_hz = 0;
  double acks_s = 10;
  // sub
  double timeout_s = 20;
  bool validate = false;
  bool volatile_durability = false;
  bool best_effort = false;
  bool quiet = false;
  int num_actions = 0;
  int max_samples = 0;
};

void Emit(const nlohmann::json& line) { std::cout << line.dump() << "\n" << std::flush; }

std::string DefaultPartition(const std::string& topic, const std::string& run) {
  // Where lift itself writes them: segments and their rewards per shard.
  return topic == "trajectory" || topic == "reward" ? ShardPartition(run, 0) : RunPartition(run);
}

template <typename T>
int RunPub(const ParticipantPtr& pp, const ProbeOptions& o, const std::string& run, const std::string& partition) {
  Writer<T> writer(pp, partition);
  std::map<uint64_t, std::string> corrupt;
  for (const std::string& c : o.corrupt) {
    const auto eq = c.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("--corrupt wants INDEX=KIND: " + c);
    const std::string kind = c.substr(eq + 1);
    const auto& kinds = PoisonKinds(o.topic);
    if (std::find(kinds.begin(), kinds.end(), kind) == kinds.end()) {
      std::string known;
      for (const auto& k : kinds) known += (known.empty() ? "" : ", ") + k;
      throw std::invalid_argument("--corrupt: topic " + o.topic + " has no poison kind '" + kind +
                                  "' (known: " + (known.empty() ? "none" : known) + ")");
    }
    corrupt[std::stoull(c.substr(0, eq))] = kind;
  }
  Emit({{"event", "ready"}, {"role", "pub"}, {"topic", o.topic}, {"partition", partition}});
  SampleStorage storage;
  T sample;
  const auto period = o.rate_hz > 0 ? std::chrono::duration<double>(1.0 / o.rate_hz) : std::chrono::duration<double>(0);
  auto write_range = [&](uint64_t begin, uint64_t end) -> int {
    auto next = Clock::now();
    for (uint64_t i = begin; i < end; ++i) {
      SampleSpec spec;
      spec.run_id = run;
      spec.index = i;
      spec.version = o.version_start + i;
      spec.size = o.size;
      spec.seed = o.seed;
      spec.keys = o.keys == 0 ? static_cast<uint32_t>(o.pre_count + o.count) : o.keys;
      if (auto it = corrupt.find(i); it != corrupt.end()) spec.corrupt = it->second;
      Fill(spec, &storage, &sample);
      const Status s = writer.WriteWithRetry(sample, std::chrono::seconds(10));
      if (!s.ok()) {
        Log()->error("write {} failed: {}", i, s.ToString());
        return kExitFailure;
      }
      Emit({{"event", "sent"}, {"index", i}, {"sample", Describe(sample)}});
      if (period.count() > 0) {
        next += std::chrono::duration_cast<Clock::duration>(period);
        std::this_thread::sleep_until(next);
      }
    }
    return kExitOk;
  };
  if (int rc = write_range(0, o.pre_count); rc != kExitOk) return rc;
  if (o.pre_count > 0) Emit({{"event", "pre_done"}});
  if (o.wait_readers > 0) {
    Log()->info("waiting up to {} s for {} reader(s) of {} in '{}'", o.wait_s, o.wait_readers, o.topic, partition);
    const Status s = writer.WaitForReaders(
        o.wait_readers, std::chrono::duration_cast<Duration>(std::chrono::duration<double>(o.wait_s)));
    if (!s.ok()) {
      Log()->error("{}", s.ToString());
      return 3;
    }
    // Matching is two-sided: give the reader's side time to match too, or
    // the first samples reach a reader that does not know the writer yet.
    std::this_thread::sleep_for(std::chrono::milliseconds(o.settle_ms));
  }
  if (int rc = write_range(o.pre_count, o.pre_count + o.count); rc != kExitOk) return rc;
  if (writer.MatchedReaders() > 0) {
    const Status acks =
        writer.WaitForAcks(std::chrono::duration_cast<Duration>(std::chrono::duration<double>(o.acks_s)));
    if (!acks.ok()) Log()->warn("{}", acks.ToString());
  }
  Emit({{"event", "done"}, {"matched_readers", writer.MatchedReaders()}});
  if (o.linger_s > 0) {
    // Stay up: transient-local history lives only as long as its writer.
    std::this_thread::sleep_for(std::chrono::duration<double>(o.linger_s));
  }
  return kExitOk;
}

template <typename T>
int RunSub(const ParticipantPtr& pp, const ProbeOptions& o, const std::string& run, const std::string& partition) {
  Counters counters;
  ValidatingReaderOptions vo;
  vo.run_id = o.validate ? run : "";
  vo.counters = &counters;
  vo.num_actions = o.num_actions;
  vo.reader.volatile_durability = o.volatile_durability;
  vo.reader.best_effort = o.best_effort;
  vo.reader.max_samples = o.max_samples;
  ValidatingReader<T> validating(pp, partition, vo);
  Reader<T>& raw = validating.reader();
  Emit({{"event", "ready"}, {"role", "sub"}, {"topic", o.topic}, {"partition", partition}});
  uint64_t received = 0;
  nlohmann::json versions = nlohmann::json::array();
  auto on_sample = [&](const T& s, const dds_sample_info_t&) {
    ++received;
    versions.push_back(VersionOf(s));
    if (!o.quiet) Emit({{"event", "sample"}, {"sample", Describe(s)}});
  };
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.timeout_s));
  while (Clock::now() < deadline && (o.count == 0 || received < o.count)) {
    const Result<int> n = o.validate ? validating.Take(on_sample, std::chrono::milliseconds(100))
                                     : raw.Take(on_sample, std::chrono::milliseconds(100));
    if (!n.ok()) {
      Log()->error("{}", n.status().ToString());
      return kExitFailure;
    }
  }
  // Keep reading after the expected count, to catch samples that should not come.
  const auto linger_end =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.linger_s));
  while (Clock::now() < linger_end) {
    const Result<int> n = o.validate ? validating.Take(on_sample, std::chrono::milliseconds(50))
                                     : raw.Take(on_sample, std::chrono::milliseconds(50));
    if (!n.ok()) return kExitFailure;
  }
  nlohmann::json dropped = nlohmann::json::object();
  for (const auto& [name, value] : counters.Snapshot()) dropped[name] = value;
  Emit({{"event", "summary"},
        {"received", received},
        {"dropped", dropped},
        {"versions", versions},
        {"matched_writers", raw.MatchedWriters()}});
  if (o.count > 0 && received < o.count) {
    Log()->error("received {} of {} {} samples within {} s", received, o.count, o.topic, o.timeout_s);
    return 3;
  }
  return kExitOk;
}

template <typename T>
int Dispatch(bool pub, const ParticipantPtr& pp, const ProbeOptions& o, const std::string& run,
             const std::string& partition) {
  return pub ? RunPub<T>(pp, o, run, partition) : RunSub<T>(pp, o, run, partition);
}

}  // namespace

int ProbeMain(int argc, char** argv) {
  return RunMain("dds-probe", [&]() -> int {
    CLI::App app{"lift-dds-probe: publish or receive any lift topic, print JSON lines"};
    CommonFlags flags;
    AddCommonFlags(app, &flags);
    ProbeOptions o;
    CLI::App* pub = app.add_subcommand("pub", "publish samples");
    CLI::App* sub = app.add_subcommand("sub", "receive samples");
    app.require_subcommand(0, 1);
    for (CLI::App* cmd : {pub, sub}) {
      cmd->add_option("--topic", o.topic,
                      "topic: scene, task, task_embedding, trajectory, "
                      "reward, weights, model, status")
          ->required()
          ->check(CLI::IsMember(TopicNames()));
      cmd->add_option("--run", o.run_id, "run id (default: run_id of the config)");
      cmd->add_option("--partition", o.partition,
                      "partition or pattern (default: <run>; trajectories and rewards <run>.shard.0)");
      cmd->add_option("--count", o.count, "samples to send / expect (sub: 0 = until timeout)");
      cmd->add_option("--linger-s", o.linger_s, "pub: stay up after writing; sub: keep reading after --count");
    }
    pub->add_option("--pre-count", o.pre_count, "samples written before waiting for readers");
    pub->add_option("--size", o.size, "payload bytes per sample");
    pub->add_option("--keys", o.keys, "instances (key = index % keys; 0 = one per sample)");
    pub->add_option("--seed", o.seed, "content seed");
    pub->add_option("--version-start", o.version_start, "version of sample 0");
    pub->add_option("--wait-readers", o.wait_readers, "wait for N readers before --count");
    pub->add_option("--wait-s", o.wait_s, "deadline for --wait-readers");
    pub->add_option("--settle-ms", o.settle_ms, "pause after readers matched");
    pub->add_option("--corrupt", o.corrupt,
                    "INDEX=KIND: sample INDEX is poison. trajectory: frames, actions, nan_bootstrap, "
                    "huge_value, positive_log_prob; reward: nan_score, huge_score; task_embedding: "
                    "nan_embedding; weights, model: overflow_shape");
    pub->add_option("--rate-hz", o.rate_hz, "pace writes (0: as fast as possible)");
    pub->add_option("--acks-s", o.acks_s, "wait for acknowledgements at the end");
    sub->add_option("--timeout-s", o.timeout_s, "deadline for --count samples");
    sub->add_flag("--validate", o.validate, "drop samples failing the checks (ValidatingReader)");
    sub->add_flag("--volatile", o.volatile_durability, "volatile reader on a state topic");
    sub->add_flag("--best-effort", o.best_effort, "best-effort reader");
    sub->add_flag("--quiet", o.quiet, "no per-sample lines, only the summary");
    sub->add_option("--num-actions", o.num_actions, "validate action indices < N");
    sub->add_option("--max-samples", o.max_samples, "reader resource limit (keep-all topics)");
    LIFT_PARSE_CLI(app, argc, argv);
    if (flags.help_config) {
      PrintConfigFields();
      return kExitOk;
    }
    InitLogging({"dds-probe", flags.id, flags.log_level, ""});
    config::RunConfig cfg;
    const ConfigSource source = LoadRunConfig(flags, &cfg);
    (void)source;
    if (!pub->parsed() && !sub->parsed()) {
      // Config check only (e.g. lift-dds-probe --config run.textproto).
      Emit({{"event", "config_ok"}, {"run_id", cfg.run_id()}, {"domain", cfg.dds().domain()}});
      return kExitOk;
    }
    const std::string run = o.run_id.empty() ? cfg.run_id() : o.run_id;
    const std::string partition = o.partition.empty() ? DefaultPartition(o.topic, run) : o.partition;
    ParticipantPtr pp = MakeParticipant({cfg.dds().domain(), cfg.dds().cyclone_config()});
    const bool is_pub = pub->parsed();
    const std::string& t = o.topic;
    if (t == "scene") return Dispatch<lift_msgs_Scene>(is_pub, pp, o, run, partition);
    if (t == "task") return Dispatch<lift_msgs_Task>(is_pub, pp, o, run, partition);
    if (t == "task_embedding") return Dispatch<lift_msgs_TaskEmbedding>(is_pub, pp, o, run, partition);
    if (t == "trajectory") return Dispatch<lift_msgs_Trajectory>(is_pub, pp, o, run, partition);
    if (t == "reward") return Dispatch<lift_msgs_Reward>(is_pub, pp, o, run, partition);
    if (t == "weights") return Dispatch<lift_msgs_Weights>(is_pub, pp, o, run, partition);
    if (t == "model") return Dispatch<lift_msgs_Model>(is_pub, pp, o, run, partition);
    return Dispatch<lift_msgs_Status>(is_pub, pp, o, run, partition);
  });
}

}  // namespace lift::dds::probe
