// lift_monitor_testpub: publishes lift topics from a separate process for
// the lift-monitor tests (type information travels only over SEDP, so the
// writer must not live in the monitor's process). Not a user tool.
#include <csignal>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "lift/common/logging.h"
#include "lift/dds/endpoint.h"
#include "lift/dds/seq.h"
#include "lift/dds/status_publisher.h"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lift_monitor_testpub: test publisher for lift_monitor_tests"};
  std::string run, topic = "trajectory";
  int period_ms = 20, frames = 5000;
  double duration_s = 20;
  app.add_option("--run", run)->required();
  app.add_option("--topic", topic, "task|trajectory");
  app.add_option("--period-ms", period_ms);
  app.add_option("--frames", frames, "bytes in Trajectory.frames");
  app.add_option("--duration", duration_s, "seconds before exiting on its own");
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGTERM, OnSignal);
  std::signal(SIGINT, OnSignal);
  lift::InitLogging({"testpub", 0, "warn", ""});

  auto pp = lift::dds::MakeParticipant({});
  lift::dds::StatusPublisher status(pp, run, "testpub", 5, std::chrono::milliseconds(100));
  status.SetState("publishing " + topic);
  std::unique_ptr<lift::dds::Writer<lift_msgs_Task>> tasks;
  std::unique_ptr<lift::dds::Writer<lift_msgs_Trajectory>> trajectories;
  if (topic == "task") {
    tasks = std::make_unique<lift::dds::Writer<lift_msgs_Task>>(pp, lift::dds::RunPartition(run));
    lift_msgs_Task task{};
    lift::dds::SetString(task.task_id, "milk_cow/4");
    lift::dds::SetString(task.run_id, run);
    lift::dds::SetString(task.instruction, "milk a \"cow\"");
    task.world_seed = 4;
    task.revision = 9;
    if (!tasks->Write(task).ok()) return 1;
  } else {
    trajectories = std::make_unique<lift::dds::Writer<lift_msgs_Trajectory>>(pp, lift::dds::ShardPartition(run, 0));
  }
  std::vector<uint8_t> blob(static_cast<size_t>(frames));
  for (size_t i = 0; i < blob.size(); ++i) blob[i] = static_cast<uint8_t>(i * 7 + 3);
  const std::vector<float> logp = {-0.5f, -1.25f};
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(duration_s);
  uint64_t seq = 0;
  while (!g_stop && std::chrono::steady_clock::now() < end) {
    if (trajectories) {
      lift_msgs_Trajectory t{};
      t.actor_id = 3;
      t.env_id = 1;
      lift::dds::SetString(t.run_id, run);
      lift::dds::SetString(t.task_id, "milk_cow/2");
      t.seq = seq++;
      t.num_steps = 2;
      lift::dds::Borrow(&t.frames, blob);
      lift::dds::Borrow(&t.log_probs, logp);
      const lift::Status s = trajectories->Write(t);
      if (!s.ok() && !s.IsTimeout()) {
        std::fprintf(stderr, "write failed: %s\n", s.ToString().c_str());
        return 1;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(period_ms));
  }
  return 0;
}
