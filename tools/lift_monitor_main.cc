// lift-monitor: watch a running lift system over DDS (see docs/monitoring.md).
#include <iostream>

#include <google/protobuf/descriptor.h>

#include "lift/common/cli.h"
#include "lift/common/config.h"
#include "lift/common/logging.h"
#include "lift/common/stop.h"
#include "lift/common/version.h"
#include "lift/monitor/monitor.h"
#include "run_config.pb.h"

namespace {

// Prints the value of a dotted field path of the resolved RunConfig (used by
// deploy/scripts to read run_id, run_dir, ... with defaults and --set applied).
std::string FieldValue(const google::protobuf::Message& root, const std::string& path) {
  const google::protobuf::Message* m = &root;
  size_t start = 0;
  while (true) {
    const size_t dot = path.find('.', start);
    const std::string name = path.substr(start, dot == std::string::npos ? dot : dot - start);
    const auto* field = m->GetDescriptor()->FindFieldByName(name);
    if (field == nullptr || field->is_repeated()) {
      throw lift::ConfigError("--get " + path, "no such (non-repeated) field '" + name + "'");
    }
    const auto* refl = m->GetReflection();
    if (dot == std::string::npos) {
      using FD = google::protobuf::FieldDescriptor;
      switch (field->cpp_type()) {
        case FD::CPPTYPE_STRING: return refl->GetString(*m, field);
        case FD::CPPTYPE_INT32: return std::to_string(refl->GetInt32(*m, field));
        case FD::CPPTYPE_INT64: return std::to_string(refl->GetInt64(*m, field));
        case FD::CPPTYPE_UINT32: return std::to_string(refl->GetUInt32(*m, field));
        case FD::CPPTYPE_UINT64: return std::to_string(refl->GetUInt64(*m, field));
        case FD::CPPTYPE_DOUBLE: return std::to_string(refl->GetDouble(*m, field));
        case FD::CPPTYPE_FLOAT: return std::to_string(refl->GetFloat(*m, field));
        case FD::CPPTYPE_BOOL: return refl->GetBool(*m, field) ? "true" : "false";
        case FD::CPPTYPE_ENUM: return refl->GetEnum(*m, field)->name();
        default: throw lift::ConfigError("--get " + path, "field '" + name + "' is a message");
      }
    }
    if (field->cpp_type() != google::protobuf::FieldDescriptor::CPPTYPE_MESSAGE) {
      throw lift::ConfigError("--get " + path, "'" + name + "' is not a message");
    }
    m = &refl->GetMessage(*m, field);
    start = dot + 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  return lift::RunMain("monitor", [&]() -> int {
    CLI::App app{
        "lift-monitor: watch a running lift system over DDS (best-effort; never slows writers).\n"
        "Discovery from the DDS built-in topics; samples decoded through type discovery."};
    app.require_subcommand(0, 1);
    app.fallthrough();  // global options may follow the subcommand
    app.set_version_flag("--version", std::string("lift ") + LIFT_VERSION);
    std::string config_path, run_id, cyclone_config, log_level;
    std::vector<std::string> overrides;
    int domain = -1;
    double duration_s = -1;
    app.add_option("--config", config_path,
                   "run configuration: run_id, dds.domain and dds.cyclone_config come from it");
    app.add_option("--set", overrides, "override a config field (repeatable)")
        ->allow_extra_args(false);  // one value per --set: positionals may follow
    app.add_option("--run-id", run_id,
                   "only this run's partitions (default: the config's run_id, "
                   "else every run)");
    app.add_option("--domain", domain, "DDS domain (default: the config's dds.domain, else 0)");
    app.add_option("--cyclone-config", cyclone_config,
                   "Cyclone DDS XML (default: dds.cyclone_config, $CYCLONEDDS_URI, or localhost)");
    app.add_option("--duration", duration_s, "seconds to observe (list/status 3, hz 5, echo 10; 0 = until Ctrl-C)");
    app.add_option("--log-level", log_level, "trace|debug|info|warn|error");
    bool help_config = false;
    app.add_flag("--help-config", help_config, "list every run config field with its default");

    auto* list = app.add_subcommand("list",
                                    "participants (host, process, role) and topics (types, "
                                    "writers, readers, partitions, QoS)");
    auto* hz = app.add_subcommand("hz", "samples/s and bytes/s per topic and writer");
    std::string hz_topic;
    hz->add_option("topic", hz_topic, "topic name (default: every topic of the run)");
    auto* echo = app.add_subcommand("echo", "print samples of a topic decoded via type discovery");
    std::string echo_topic;
    size_t max_samples = 0, max_elements = 16;
    echo->add_option("topic", echo_topic, "topic name, e.g. lift_task")->required();
    echo->add_option("-n,--count", max_samples, "stop after N samples");
    echo->add_option("--max-elements", max_elements,
                     "print sequences up to this length; longer: size and hash (default 16)");
    auto* status = app.add_subcommand("status", "one table of every process from Status heartbeats");
    auto* resolve =
        app.add_subcommand("config", "print fields of the resolved run config, one per line (for deploy scripts)");
    std::vector<std::string> fields;
    resolve->add_option("field", fields, "dotted field paths, e.g. run_id dds.domain")->required();
    LIFT_PARSE_CLI(app, argc, argv);
    if (help_config) {
      lift::PrintConfigFields();
      return 0;
    }
    if (app.get_subcommands().empty()) {
      std::cerr << app.help() << "a subcommand is required (list, hz, echo, status, config)\n";
      return lift::kExitUsage;
    }

    lift::InitLogging({"monitor", 0, log_level, ""});
    lift::config::RunConfig cfg;
    if (!config_path.empty() || !overrides.empty()) {
      lift::CommonFlags flags;
      flags.config_path = config_path;
      flags.overrides = overrides;
      (void)lift::LoadRunConfig(flags, &cfg);
    }
    if (resolve->parsed()) {
      for (const std::string& f : fields) std::cout << FieldValue(cfg, f) << "\n";
      return 0;
    }

    lift::monitor::MonitorOptions options;
    options.domain = domain >= 0 ? static_cast<uint32_t>(domain) : cfg.dds().domain();
    options.cyclone_config = !cyclone_config.empty() ? cyclone_config : cfg.dds().cyclone_config();
    options.run_id = !run_id.empty() ? run_id : (config_path.empty() && overrides.empty()) ? "" : cfg.run_id();
    const double default_s = hz->parsed() ? 5 : echo->parsed() ? 10 : 3;
    const double seconds = duration_s >= 0 ? duration_s : default_s;
    options.duration = std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000));
    options.max_samples = max_samples;
    options.format.max_elements = max_elements;
    options.stop = &lift::ProcessStop();
    lift::InstallStopSignals();

    lift::monitor::Monitor monitor(options);
    if (list->parsed()) return monitor.List(std::cout);
    if (hz->parsed()) return monitor.Hz(hz_topic, std::cout);
    if (echo->parsed()) return monitor.Echo(echo_topic, std::cout);
    if (status->parsed()) return monitor.StatusTable(std::cout);
    return lift::kExitUsage;
  });
}
