# learner/: policy (policy/), PPO core (ppo/), baselines' intrinsic rewards
# (apt/), zero-shot evaluation (eval/), and the learner process.
# Order matters: each sub-library may use the ones before it.
foreach(sub policy ppo apt eval)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()

# Segment/reward join, episode assembly, per-iteration batches: plain C++.
lift_add_library(NAME lift_learner_core
  SOURCES src/joiner.cc src/learning_summary.cc
  DEPS lift::common)

lift_add_test(NAME lift_learner_core_tests
  SOURCES src/joiner_test.cc src/learning_summary_test.cc
  DEPS lift::learner_core
  TIMEOUT 60)

# The learner process (and the single-process benchmark loop).
if(TARGET lift_ppo AND TARGET lift_reward_stabilization AND TARGET lift_vlm AND TARGET lift_apt)
  lift_add_library(NAME lift_learner TORCH
    SOURCES src/learner.cc src/checkpoint.cc src/episodes.cc src/bench_local.cc
    DEPS lift::learner_core lift::ppo lift::policy lift::actors_core lift::dds lift::msgs
         lift::common_torch lift::reward_stabilization lift::vlm lift::apt)
  lift_add_binary(NAME lift-learner TORCH
    SOURCES main.cc
    DEPS lift::learner CLI11::CLI11)
  lift_add_test(NAME lift_learner_tests TORCH
    SOURCES src/episodes_test.cc
    DEPS lift::learner lift::actors_core
    TIMEOUT 120)
  # The shared torch PCH is built for a PIC library; -fPIC after -fPIE
  # matches it (GCC refuses to mix them: -Winvalid-pch).
  target_compile_options(lift-learner PRIVATE -fPIC)
  if(TARGET lift_learner_tests)
    target_compile_options(lift_learner_tests PRIVATE -fPIC)
  endif()
endif()
