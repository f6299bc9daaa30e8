// lift-bench-ppo: learner PPO samples/s vs raw forward+backward of the
// trainable model on the same minibatches (docs/benchmarks.md).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>

#include <torch/torch.h>

#include "lift/common/cli.h"
#include "lift/common/compute_threads.h"
#include "lift/common/logging.h"
#include "lift/policy/config_check.h"
#include "lift/policy/policy.h"
#include "lift/ppo/ppo.h"
#include "run_config.pb.h"

namespace {

// Episodes acted by the policy on random frames: the shapes, lengths and
// log-probs of real ones (PPO cost does not depend on the pixels).
std::vector<lift::ppo::Episode> MakeEpisodes(lift::policy::PolicyNet net, int count, int steps) {
  const auto& pc = net->config();
  const size_t frame = size_t(pc.height()) * pc.width() * 3;
  std::mt19937 rng(1);
  lift::policy::ActingPolicy acting(net, count);
  std::vector<lift::ppo::Episode> out(count);
  std::vector<float> tau(net->instruction_dim(), 0.f);
  tau[0] = 1.f;
  for (auto& e : out) {
    e.task_id = "bench";
    e.instruction = tau;
    e.height = int(pc.height());
    e.width = int(pc.width());
    e.observations.resize(frame * steps);
    for (auto& b : e.observations) b = uint8_t(rng());
    e.truncated = true;
  }
  auto taus = torch::tensor(tau).unsqueeze(0).repeat({count, 1});
  for (int t = 0; t < steps; ++t) {
    std::vector<const uint8_t*> ptrs;
    for (auto& e : out) ptrs.push_back(e.observations.data() + t * frame);
    auto s = acting.Act(ptrs, taus, std::vector<bool>(count, true), true, t);
    for (int i = 0; i < count; ++i) {
      out[i].actions.push_back(s.actions[i]);
      out[i].behaviour_log_probs.push_back(s.log_probs[i]);
      out[i].values.push_back(s.values[i]);
      const float r = float(rng() % 100) / 1000.f;
      out[i].raw_rewards.push_back(r);
      out[i].rewards.push_back(r);
    }
  }
  for (auto& e : out) e.bootstrap_value = e.values.back();
  return out;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  return lift::RunMain("bench-ppo", [&]() -> int {
    CLI::App app{"lift-bench-ppo: PPO update samples/s vs raw forward+backward"};
    lift::CommonFlags flags;
    lift::AddCommonFlags(app, &flags);
    int episodes = 8, steps = 200, repeats = 3, prepare_threads = 0;
    app.add_option("--episodes", episodes, "episodes per PPO iteration");
    app.add_option("--steps", steps, "steps per episode");
    app.add_option("--repeats", repeats, "measurements (the median is reported)");
    app.add_option("--prepare-threads", prepare_threads,
                   "torch threads of the update's preparation, as learner.prepare_threads (0: torch_threads); "
                   "the epochs and the preparation ahead run on torch_threads, as in the learner");
    LIFT_PARSE_CLI(app, argc, argv);
    if (flags.help_config) {
      lift::PrintConfigFields();
      return 0;
    }
    lift::InitLogging({"bench-ppo", flags.id, flags.log_level, ""});
    lift::config::RunConfig cfg;
    auto source = lift::LoadRunConfig(flags, &cfg);
    lift::policy::ThrowIfInvalid(lift::policy::ValidatePolicyConfig(cfg.learner().policy()), source, "learner.policy");
    lift::policy::ThrowIfInvalid(lift::ppo::ValidatePpoConfig(cfg.learner().ppo()), source, "learner.ppo");
    if (episodes < 1 || steps < 1 || repeats < 1) throw std::invalid_argument("counts must be >= 1");
    lift::SetComputeThreads(int(cfg.torch_threads()));
    lift::policy::PolicyNet net(cfg.learner().policy());
    auto batch = MakeEpisodes(net, episodes, steps);
    auto ppo_cfg = cfg.learner().ppo();
    ppo_cfg.set_target_kl(1e30);  // every epoch runs: the same work as the raw loop
    const int passes = int(ppo_cfg.max_epochs());
    const int threads = int(cfg.torch_threads());
    std::vector<double> update_rate, loop_rate, raw_rate, encode_s, ahead_rate, ahead_s;
    bool ahead_identical = true;
    for (int r = 0; r < repeats; ++r) {
      lift::policy::PolicyNet fresh(cfg.learner().policy());
      lift::ppo::PpoTrainer trainer(fresh, ppo_cfg);
      trainer.SetPhaseThreads(prepare_threads, threads);
      auto stats = trainer.Update(batch);
      update_rate.push_back(stats.samples / stats.seconds);
      loop_rate.push_back(stats.samples / (stats.seconds - stats.encode_seconds));
      encode_s.push_back(stats.encode_seconds);
      // The learner's path (learner.prepare_ahead): every episode prepared
      // while the actors act, untimed here; then the update.
      lift::policy::PolicyNet ahead_net(cfg.learner().policy());
      lift::ppo::PpoTrainer ahead(ahead_net, ppo_cfg);
      ahead.SetPhaseThreads(prepare_threads, threads);
      std::vector<lift::ppo::PreparedEpisodePtr> prepared;
      const auto t0 = std::chrono::steady_clock::now();
      for (const auto& e : batch) prepared.push_back(ahead.PrepareEpisode(e, threads));
      ahead_s.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      auto ahead_stats = ahead.Update(batch, prepared);
      ahead_rate.push_back(ahead_stats.samples / ahead_stats.seconds);
      auto pa = fresh->TrainableNamed(), pb = ahead_net->TrainableNamed();
      for (size_t i = 0; i < pa.size(); ++i)
        ahead_identical = ahead_identical && torch::equal(pa[i].second, pb[i].second);
      lift::policy::PolicyNet raw_net(cfg.learner().policy());
      lift::ppo::PpoTrainer raw(raw_net, ppo_cfg);
      int64_t samples = 0;
      const double seconds = raw.RawForwardBackward(batch, passes, &samples);
      raw_rate.push_back(samples / seconds);
    }
    const auto& pc = cfg.learner().policy();
    std::printf(
        "PPO learner benchmark: %d episodes x %d steps, %d epochs, minibatch %u (segment %u), "
        "policy hidden %u layers %u context %u, %d torch threads (preparation %d)\n",
        episodes, steps, passes, ppo_cfg.minibatch(), ppo_cfg.segment(), pc.hidden(), pc.layers(), pc.context(),
        threads, prepare_threads > 0 ? prepare_threads : threads);
    const double u = Median(update_rate), l = Median(loop_rate), w = Median(raw_rate);
    std::printf("raw forward+backward      %10.0f samples/s\n", w);
    std::printf("PPO epochs (no encode)    %10.0f samples/s   ratio %.3f\n", l, l / w);
    std::printf("PPO Update (all included) %10.0f samples/s   ratio %.3f   (encode+prior pass %.2f s)\n", u, u / w,
                Median(encode_s));
    const double a = Median(ahead_rate);
    std::printf(
        "PPO Update, prepared ahead %9.0f samples/s   ratio %.3f   (preparation ahead %.2f s on %d threads; "
        "parameters bit for bit those of the Update above: %s)\n",
        a, a / w, Median(ahead_s), threads, ahead_identical ? "yes" : "NO");
    return 0;
  });
}
