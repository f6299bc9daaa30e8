#include "lift/proposer/options.h"

#include <cstdlib>
#include <stdexcept>

#include "lift/common/logging.h"
#include "run_config.pb.h"

namespace lift::proposer {

ProposerSettings SettingsFromConfig(const config::RunConfig& cfg, const ConfigSource& source) {
  const config::ProposerConfig& pc = cfg.proposer();
  auto where = [&](const std::string& field) { return source.Where("proposer." + field); };
  ProposerSettings s;
  s.run_id = cfg.run_id();
  s.run_dir = cfg.run_dir();
  s.backend = pc.backend();
  if (s.backend != "builtin" && s.backend != "openai" && s.backend != "file") {
    throw ConfigError(where("backend"), "backend '" + s.backend + "' must be \"builtin\", \"openai\" or \"file\"");
  }
  if (pc.cache_file().empty()) throw ConfigError(where("cache_file"), "must not be empty");
  s.cache_path = pc.cache_file()[0] == '/' ? pc.cache_file() : s.run_dir + "/" + pc.cache_file();
  if (pc.reply_retries() > 10) throw ConfigError(where("reply_retries"), "must be in 0..10");
  if (pc.max_words() < 1 || pc.max_words() > 32) {
    throw ConfigError(where("max_words"), "must be in 1..32");
  }
  if (pc.max_negatives() > 16) {
    throw ConfigError(where("max_negatives"), "must be in 0..16 (the Task message holds 16)");
  }
  if (pc.queue_capacity() < 1 || pc.queue_capacity() > 100000) {
    throw ConfigError(where("queue_capacity"), "must be in 1..100000");
  }
  s.proposer.parse.max_words = static_cast<int>(pc.max_words());
  s.proposer.parse.max_negatives = static_cast<int>(pc.max_negatives());
  s.proposer.reply_retries = static_cast<int>(pc.reply_retries());
  s.proposer.fallback_to_builtin = pc.fallback_to_builtin();
  s.proposer.repropose_changed_scenes = pc.repropose_changed_scenes();
  if (pc.max_reproposals() > 1000) throw ConfigError(where("max_reproposals"), "must be in 0..1000");
  s.proposer.max_reproposals = static_cast<int>(pc.max_reproposals());
  s.prepublish = pc.prepublish_training_states();
  s.precompute_episode_seed = pc.precompute_episode_seed();
  s.queue_capacity = static_cast<int>(pc.queue_capacity());

  const auto& b = pc.builtin();
  if (b.infeasible_rate() < 0 || b.infeasible_rate() > 1) {
    throw ConfigError(where("builtin.infeasible_rate"), "must be in [0, 1]");
  }
  if (b.num_negatives() > 16) throw ConfigError(where("builtin.num_negatives"), "must be in 0..16");
  s.builtin.infeasible_rate = b.infeasible_rate();
  s.builtin.paraphrase = b.paraphrase();
  s.builtin.num_negatives = static_cast<int>(b.num_negatives());
  s.builtin.seed = pc.seed() != 0 ? pc.seed() : cfg.seed();

  s.file_path = pc.file().path();
  if (s.backend == "file" && s.file_path.empty()) {
    throw ConfigError(where("file.path"), "backend \"file\" needs proposer.file.path");
  }

  const auto& o = pc.openai();
  s.openai.base_url = o.base_url();
  s.openai.endpoint = o.endpoint();
  s.openai.model = o.model();
  s.api_key_env = o.api_key_env();
  if (!s.api_key_env.empty()) {
    const char* key = std::getenv(s.api_key_env.c_str());
    if (key != nullptr) s.openai.api_key = key;
  }
  s.openai.temperature = o.temperature();
  s.openai.retry_temperature = o.retry_temperature();
  s.openai.max_tokens = static_cast<int>(o.max_tokens());
  if (o.stop_size() > 0) {
    s.openai.stop.clear();
    if (!(o.stop_size() == 1 && o.stop(0).empty())) {
      for (const auto& st : o.stop()) s.openai.stop.push_back(st);
    }
  }
  s.openai.seed = o.seed();
  s.openai.system_prompt = o.system_prompt();
  s.openai.request_timeout_s = o.request_timeout_s();
  s.openai.connect_timeout_s = o.connect_timeout_s();
  s.openai.max_retries = static_cast<int>(o.max_retries());
  s.openai.backoff_initial_s = o.backoff_initial_s();
  s.openai.backoff_max_s = o.backoff_max_s();
  s.openai.deadline_s = o.deadline_s();
  s.openai.max_concurrent_requests = static_cast<int>(o.max_concurrent_requests());
  s.openai.health_path = o.health_path();
  s.openai.health_timeout_s = o.health_timeout_s();
  s.openai.extra_body_json = o.extra_body_json();
  s.on_unreachable = o.on_unreachable();
  if (s.on_unreachable != "fallback" && s.on_unreachable != "exit") {
    throw ConfigError(where("openai.on_unreachable"), "must be \"fallback\" or \"exit\"");
  }
  try {
    ValidateOpenAiOptions(s.openai);
  } catch (const std::invalid_argument& e) {
    // The message starts with "openai.<field> ...".
    const std::string m = e.what();
    const std::string field = m.substr(0, m.find(' '));
    throw ConfigError(where(field), m);
  }
  s.workers = s.backend == "openai" ? s.openai.max_concurrent_requests : 1;

  s.training_seed = static_cast<int>(cfg.world().training_seed());
  if (s.training_seed < 1 || s.training_seed > 3) {
    throw ConfigError(source.Where("world.training_seed"), "must be 1, 2 or 3");
  }
  for (const auto& setup : cfg.world().setups()) s.setups.push_back(setup);
  s.world_height = static_cast<int>(cfg.world().height());
  s.world_width = static_cast<int>(cfg.world().width());
  s.world_max_steps = static_cast<int>(cfg.world().max_steps());
  return s;
}

std::unique_ptr<Backend> MakeBackend(const ProposerSettings& s, Counters* counters, const StopToken* stop) {
  if (s.backend == "file") {
    auto backend = std::make_unique<FileBackend>(s.file_path);
    Log()->info("file backend: {} proposals from {}", backend->size(), s.file_path);
    return backend;
  }
  if (s.backend == "openai") {
    if (s.openai.api_key.empty() && !s.api_key_env.empty()) {
      Log()->info("openai: ${} is not set: sending no API key", s.api_key_env);
    }
    auto backend = std::make_unique<OpenAiBackend>(s.openai, counters);
    const Status health = backend->client().CheckHealth(stop);
    if (health.ok()) return backend;
    if (health.IsClosed()) throw std::runtime_error("stopped during the LLM health check");
    counters->Add("health_check_failed");
    if (s.on_unreachable == "exit") {
      throw std::runtime_error(health.message() + " (proposer.openai.on_unreachable=exit)");
    }
    Log()->error(
        "{} -- using the builtin proposer for this run "
        "(proposer.openai.on_unreachable=fallback)",
        health.message());
    return std::make_unique<BuiltinBackend>(s.builtin);
  }
  return std::make_unique<BuiltinBackend>(s.builtin);
}

}  // namespace lift::proposer
