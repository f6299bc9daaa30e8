// lift-actor --config FILE --id N: K environments, batched policy inference,
// Trajectory segments over DDS. See docs/training.md.
#include <torch/torch.h>

#include "lift/actors/actor.h"
#include "lift/common/cli.h"
#include "lift/common/compute_threads.h"
#include "lift/common/logging.h"
#include "lift/common/process.h"
#include "lift/common/stop.h"
#include "run_config.pb.h"

int main(int argc, char** argv) {
  return lift::RunMain("actor", [&]() -> int {
    CLI::App app{"lift-actor: environments + local policy inference, trajectories over DDS"};
    lift::CommonFlags flags;
    lift::AddCommonFlags(app, &flags);
    LIFT_PARSE_CLI(app, argc, argv);
    if (flags.help_config) {
      lift::PrintConfigFields();
      return lift::kExitOk;
    }
    lift::config::RunConfig cfg;
    const lift::ConfigSource source = lift::LoadRunConfig(flags, &cfg);
    lift::actors::ValidateActorConfig(cfg, source);
    // Before any thread starts: threads inherit it.
    const lift::Status nice = lift::SetNiceness(static_cast<int>(cfg.actor().niceness()));
    lift::InitLogging({"actor", flags.id, flags.log_level, ""});
    lift::LogNiceness(nice, "actor.niceness", static_cast<int>(cfg.actor().niceness()));
    lift::SetComputeThreads(static_cast<int>(cfg.torch_threads()));
    lift::InstallStopSignals();
    lift::actors::Actor actor(cfg, static_cast<uint32_t>(flags.id));
    actor.Run();
    return lift::kExitOk;
  });
}
