// lift-proposer: the task proposer (docs/proposer.md).
//   lift-proposer [serve] --config FILE     Scene -> Task over DDS (default)
//   lift-proposer precompute --config FILE  fill the cache for the training start states
//   lift-proposer parse [--max-words N]     parse one reply from stdin, print JSON
//                                           (or the rejection reason, exit 1)
//   lift-proposer prompt --scene SPEC       print the exact prompt
//   lift-proposer oracle                    the paper's human tasks as a file-backend CSV
#include <atomic>
#include <chrono>
#include <iostream>
#include <iterator>
#include <memory>
#include <mutex>
#include <thread>

#include "lift/common/cli.h"
#include "lift/common/logging.h"
#include "lift/common/workers.h"
#include "lift/proposer/options.h"
#include "lift/proposer/parser.h"
#include "lift/proposer/prompt.h"
#include "lift/proposer/service.h"
#include "lift/proposer/training_scenes.h"
#include "lift/world/setup.h"
#include "run_config.pb.h"

namespace {

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

int Precompute(const lift::proposer::ProposerSettings& settings) {
  using namespace lift::proposer;
  lift::Counters counters;
  std::unique_ptr<Backend> backend = MakeBackend(settings, &counters);
  ProposalStore store(settings.cache_path, backend->Key());
  Proposer proposer(std::move(backend), settings.builtin, settings.proposer, &store, &counters);
  const std::vector<StartStateScene> scenes = TrainingScenes(settings);
  std::vector<Resolution> results(scenes.size());
  std::atomic<size_t> next{0};
  lift::WorkerThreads threads(lift::ProcessStop());
  for (int w = 0; w < settings.workers; ++w) {
    threads.Spawn("precompute " + std::to_string(w), [&] {
      for (size_t i = next++; i < scenes.size() && !lift::ProcessStop().requested(); i = next++) {
        results[i] = proposer.Resolve(scenes[i]);
      }
    });
  }
  threads.Join();
  int failed = 0;
  for (size_t i = 0; i < scenes.size(); ++i) {
    const Resolution& r = results[i];
    if (r.outcome == Resolution::Outcome::kFailed) {
      ++failed;
      std::cout << scenes[i].start_state << "\tfailed\t" << r.status.ToString() << "\n";
      continue;
    }
    std::cout << scenes[i].start_state << "\t" << OutcomeName(r.outcome) << "\trev " << r.proposal.revision << "\t"
              << r.proposal.backend << (r.proposal.fallback ? " (fallback)" : "") << "\t" << r.proposal.instruction
              << "\t[" << SceneSpec(scenes[i].scene) << "]\n";
  }
  std::cout << scenes.size() << " start states, " << counters.Get("requests") << " backend requests, "
            << counters.Get("cache_hits") << " cache hits, " << counters.Get("unchanged") << " unchanged, "
            << counters.Get("fallbacks") << " fallbacks, " << failed << " failed; cache " << settings.cache_path
            << "\n";
  return failed == 0 ? lift::kExitOk : lift::kExitFailure;
}

}  // namespace

int main(int argc, char** argv) {
  return lift::RunMain("proposer", [&]() -> int {
    CLI::App app{"lift-proposer: proposes task instructions for training start states"};
    lift::CommonFlags flags;
    lift::AddCommonFlags(app, &flags);
    app.require_subcommand(0, 1);
    CLI::App* serve = app.add_subcommand("serve", "Scene -> Task over DDS (the default)");
    CLI::App* precompute = app.add_subcommand("precompute", "fill the proposal cache for all training start states");
    CLI::App* parse = app.add_subcommand("parse", "parse one raw reply from stdin, print JSON");
    int max_words = 8;
    parse->add_option("--max-words", max_words, "longest accepted task in words");
    CLI::App* prompt = app.add_subcommand("prompt", "print the exact prompt for a scene");
    std::string scene_spec;
    prompt->add_option("--scene", scene_spec, "e.g. \"objects=grass,wheat;entities=cow;item=bucket\"")->required();
    CLI::App* oracle = app.add_subcommand("oracle", "print the paper's human task descriptions as a file-backend CSV");
    for (CLI::App* sub : {serve, precompute, parse, prompt, oracle}) sub->fallthrough();
    LIFT_PARSE_CLI(app, argc, argv);
    if (flags.help_config) {
      lift::PrintConfigFields();
      return lift::kExitOk;
    }

    if (parse->parsed()) {
      const std::string reply((std::istreambuf_iterator<char>(std::cin)), std::istreambuf_iterator<char>());
      lift::proposer::ParseOptions options;
      options.max_words = max_words;
      lift::Result<lift::proposer::ParsedReply> r = lift::proposer::ParseReply(reply, options);
      if (!r.ok()) {
        // "rejected: refusal (the reply declines to propose: 'i'm sorry')"
        const std::string reason = lift::proposer::RejectReason(r.status());
        std::string detail = r.status().message();
        if (detail.rfind(reason + ": ", 0) == 0) detail = detail.substr(reason.size() + 2);
        std::cerr << "lift-proposer parse: rejected: " << reason << " (" << detail << ")\n";
        return lift::kExitFailure;
      }
      std::cout << lift::proposer::ToJson(*r) << "\n";
      return lift::kExitOk;
    }
    if (prompt->parsed()) {
      std::cout << lift::proposer::BuildPrompt(lift::proposer::ParseSceneSpec(scene_spec));
      return lift::kExitOk;
    }
    if (oracle->parsed()) {
      std::cout << "task,instruction\n";
      for (const auto setup : lift::world::AllSetups()) {
        std::cout << lift::world::SetupName(setup) << "," << CsvField(lift::world::HumanInstruction(setup)) << "\n";
      }
      return lift::kExitOk;
    }

    lift::config::RunConfig cfg;
    const lift::ConfigSource source = lift::LoadRunConfig(flags, &cfg);
    lift::InitLogging({"proposer", flags.id, flags.log_level, ""});
    const lift::proposer::ProposerSettings settings = lift::proposer::SettingsFromConfig(cfg, source);
    for (const std::string& setup : settings.setups) {
      try {
        (void)lift::world::ParseSetup(setup);
      } catch (const std::invalid_argument& e) {
        throw lift::ConfigError(source.Where("world.setups"), e.what());
      }
    }
    lift::Log()->info("backend {}, cache {}, run '{}'", settings.backend, settings.cache_path, settings.run_id);
    lift::InstallStopSignals();
    if (precompute->parsed()) return Precompute(settings);

    lift::proposer::ServiceDds dds;
    dds.domain = cfg.dds().domain();
    dds.cyclone_config = cfg.dds().cyclone_config();
    dds.status_period_s = cfg.dds().status_period_s();
    dds.id = static_cast<uint32_t>(flags.id);
    std::unique_ptr<lift::proposer::Service> service;
    try {
      service = std::make_unique<lift::proposer::Service>(settings, dds, lift::ProcessStop());
    } catch (const std::exception& e) {
      if (!lift::ProcessStop().requested()) throw;
      lift::Log()->info("stopped during start-up ({})", e.what());
      return lift::kExitOk;
    }
    const int rc = service->Run();
    lift::Log()->info("stopped");
    return rc;
  });
}
