// Tiny configurations and helpers shared by the tests of the policy and of
// what trains it (policy, prior, learner checkpoints). Test code only.
#pragma once

#include <torch/torch.h>

#include "lift/policy/policy.h"
#include "lift/world/world.h"

namespace lift::policy::testing {

inline lift::config::PolicyConfig TinyConfig() {
  lift::config::PolicyConfig c;
  c.set_height(16);
  c.set_width(16);
  c.set_hidden(32);
  c.set_layers(2);
  c.set_heads(2);
  c.set_context(4);
  c.set_adapter_factor(8);
  c.set_instruction_dim(8);
  c.set_cnn_width(4);
  c.set_mlp_ratio(2);
  return c;
}

// World options of TinyConfig's frame size (16x16) and the given time limit.
inline lift::world::WorldOptions TinyWorld(int max_steps) {
  lift::world::WorldOptions o;
  o.height = 16;
  o.width = 16;
  o.max_steps = max_steps;
  return o;
}

inline torch::Tensor Instructions(int64_t n, int64_t d, uint64_t seed) {
  torch::manual_seed(seed);
  auto t = torch::randn({n, d});
  return t / t.norm(2, 1, true);
}

// Gives every adapter g a non-zero value so the adapted policy differs from
// the prior (as after training).
inline void PerturbAdapters(PolicyNet& net, double scale, uint64_t seed) {
  torch::manual_seed(seed);
  torch::NoGradGuard no_grad;
  for (auto& p : net->named_parameters(true)) {
    if (p.key().find("adapter_g") != std::string::npos) {
      p.value().copy_(torch::randn(p.value().sizes()) * scale);
    }
  }
}

}  // namespace lift::policy::testing
