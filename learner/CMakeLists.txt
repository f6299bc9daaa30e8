# learner/: PPO core (ppo/), the baselines' intrinsic rewards (apt/), zero-shot
# evaluation (eval/), and the learner process (lift_learner_core: arrival
# checks, the segment/reward join, the checkpoint manifest and the learning
# summary, plain C++ without torch or DDS entities; lift_learner_loop:
# LearnerCore, the join -> PPO -> publish loop behind ports, no DDS;
# lift_learner: its DDS adapter and the single-process benchmark loop;
# lift-learner).
add_subdirectory(ppo)
add_subdirectory(apt)
add_subdirectory(eval)

# The checkpoint manifest's parse and checks: the learner's resume and the
# evaluator's checkpoint loader share it.
lift_add_library(NAME lift_checkpoint_manifest
  SOURCES src/checkpoint_manifest.cc
  DEPS lift::common lift::proto)

lift_add_library(NAME lift_learner_core
  SOURCES src/joiner.cc src/learning_summary.cc src/arrivals.cc
  DEPS lift::common lift::dds lift::checkpoint_manifest)

lift_add_test(NAME lift_learner_core_tests
  SOURCES src/joiner_test.cc src/learning_summary_test.cc src/arrivals_test.cc src/checkpoint_manifest_test.cc
  DEPS lift::learner_core
  TIMEOUT 60)

lift_add_fuzzer(NAME lift_fuzz_arrivals SOURCES src/arrivals_fuzz.cc DEPS lift::learner_core)
lift_add_fuzzer(NAME lift_fuzz_checkpoint_manifest SOURCES src/checkpoint_manifest_fuzz.cc DEPS lift::learner_core
  SEEDS tests/fuzz/seeds/checkpoint_manifest)

lift_add_library(NAME lift_learner_loop TORCH
  SOURCES src/learner_core.cc src/checkpoint.cc src/episodes.cc
  DEPS lift::learner_core lift::ppo lift::policy lift::tasks lift::dds lift::common_torch
       lift::reward_stabilization lift::apt)

lift_add_library(NAME lift_learner TORCH
  SOURCES src/learner.cc src/bench_local.cc
  DEPS lift::learner_loop lift::learner_core lift::policy lift::tasks lift::actors_core lift::dds lift::msgs
       lift::common_torch lift::reward_stabilization lift::vlm)

lift_add_binary(NAME lift-learner TORCH
  SOURCES main.cc
  DEPS lift::learner CLI11::CLI11)

lift_add_test(NAME lift_learner_tests TORCH
  SOURCES src/episodes_test.cc src/checkpoint_test.cc src/learner_core_test.cc
  DEPS lift::learner_loop lift::actors_core
  TIMEOUT 120)
