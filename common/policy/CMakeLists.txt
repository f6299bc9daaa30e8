# lift_policy: the adapter policy over a frozen behaviour prior, acting, the
# batched rollout (K worlds through the acting policy), the policy checkpoint
# format, recorded rollouts, behaviour cloning. The actors act with it, the
# learner trains it, lift-prior (tools/) clones it.
lift_add_library(NAME lift_policy TORCH
  SOURCES src/policy.cc src/acting.cc src/serialize.cc src/prior.cc
          src/config_check.cc src/rollout.cc src/record.cc
  DEPS lift::common lift::common_torch lift::proto lift::world)

lift_add_test(NAME lift_policy_tests TORCH
  SOURCES src/policy_test.cc src/prior_test.cc src/rollout_test.cc src/record_test.cc
  DEPS lift::policy
  TIMEOUT 120)
