# lift_eval: zero-shot evaluation on the 8 target tasks (scripted, no-op and
# network policies), aggregation over checkpoints and training seeds,
# Markdown/CSV reports and GIFs; lift-eval. See docs/evaluation.md.
if(NOT TARGET lift_world OR NOT TARGET lift_image)
  message(STATUS "learner/eval: lift::world / lift::image not built yet, skipping lift_eval")
  return()
endif()

set(eval_sources src/tasks.cc src/evaluator.cc src/report.cc src/config.cc)
set(eval_deps lift::common lift::proto lift::world lift::image)
# Network policies need the policy library and the reward model (for the
# instruction embeddings).
if(TARGET lift_policy AND TARGET lift_vlm)
  list(APPEND eval_sources src/net_policy.cc src/calibrate.cc)
  list(APPEND eval_deps lift::policy lift::vlm lift::common_torch lift::reward_stabilization)
  set(LIFT_EVAL_NET ON)
else()
  message(STATUS "learner/eval: lift::policy or lift::vlm missing: lift-eval without network policies")
  set(LIFT_EVAL_NET OFF)
endif()

lift_add_library(NAME lift_eval TORCH SOURCES ${eval_sources} DEPS ${eval_deps})
if(LIFT_EVAL_NET)
  target_compile_definitions(lift_eval PUBLIC LIFT_EVAL_HAS_NET=1)
endif()
if(TARGET lift_apt)
  target_link_libraries(lift_eval PUBLIC lift::apt)
  target_compile_definitions(lift_eval PUBLIC LIFT_EVAL_HAS_APT=1)
endif()

lift_add_binary(NAME lift-eval TORCH SOURCES src/main.cc DEPS lift::eval)

set(eval_tests src/evaluator_test.cc src/report_test.cc src/config_test.cc)
if(LIFT_EVAL_NET)
  list(APPEND eval_tests src/net_policy_test.cc)
endif()
lift_add_test(NAME lift_eval_tests TORCH SOURCES ${eval_tests} DEPS lift::eval TIMEOUT 300)
