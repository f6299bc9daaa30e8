#include "lift/policy/record.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "lift/common/hash.h"
#include "lift/policy/rollout.h"

namespace lift::policy {

std::vector<RecordedRollout> RecordRollouts(PolicyNet net, const std::vector<RecordJob>& jobs,
                                            const lift::world::WorldOptions& world, int num_envs, uint64_t seed) {
  std::vector<RecordedRollout> out(jobs.size());
  if (jobs.empty()) return out;
  const int k_envs = std::max(1, std::min<int>(num_envs, static_cast<int>(jobs.size())));
  BatchedRollout rollout(net, {k_envs, world, /*sample=*/true});
  const std::vector<float> no_instruction(static_cast<size_t>(net->instruction_dim()), 0.f);
  const size_t bytes = static_cast<size_t>(world.height) * world.width * 3;
  std::vector<int> slot_job(static_cast<size_t>(k_envs), -1);
  size_t next = 0;
  auto append_frame = [&](int env, RecordedRollout& r) {
    const uint8_t* f = rollout.frame(env);
    r.frames.insert(r.frames.end(), f, f + bytes);
    ++r.num_frames;
  };
  auto start = [&](int env) {
    slot_job[static_cast<size_t>(env)] = -1;
    if (next >= jobs.size()) return;
    const RecordJob& j = jobs[next];
    RecordedRollout& r = out[next];
    slot_job[static_cast<size_t>(env)] = static_cast<int>(next++);
    r.job = j;
    r.frames.reserve(static_cast<size_t>(world.max_steps + 1) * bytes);
    rollout.Begin(env, j.setup, j.world_seed, j.episode_seed, no_instruction);
    append_frame(env, r);
  };
  for (int k = 0; k < k_envs; ++k) start(k);
  torch::NoGradGuard no_grad;
  for (uint64_t call = 0; rollout.num_active() > 0; ++call) {
    const auto& steps = rollout.Step(lift::Hash64("record/" + std::to_string(seed) + "/" + std::to_string(call)));
    for (int k = 0; k < k_envs; ++k) {
      const int j = slot_job[static_cast<size_t>(k)];
      if (j < 0) continue;
      if (steps[static_cast<size_t>(k)].failed) throw std::runtime_error("record: an embedded world failed a step");
      RecordedRollout& r = out[static_cast<size_t>(j)];
      append_frame(k, r);
      const auto& ev = steps[static_cast<size_t>(k)].events;
      r.events.insert(r.events.end(), ev.begin(), ev.end());
      if (!r.success && rollout.world(k).Success(r.job.setup)) {
        r.success = true;
        r.first_success_step = rollout.world(k).step();
      }
      if (steps[static_cast<size_t>(k)].ended()) start(k);
    }
  }
  return out;
}

}  // namespace lift::policy
