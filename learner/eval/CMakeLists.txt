# lift_eval: zero-shot evaluation on the 8 target tasks (scripted, no-op and
# network policies), aggregation over checkpoints and training seeds,
# Markdown/CSV reports and GIFs, the reward calibration (lift-eval in tools/).
# See docs/evaluation.md.
lift_add_library(NAME lift_eval TORCH
  SOURCES src/tasks.cc src/evaluator.cc src/report.cc src/config.cc src/net_policy.cc src/calibrate.cc
  DEPS lift::common lift::proto lift::world lift::image lift::policy lift::vlm lift::vlm_train lift::common_torch
       lift::checkpoint_manifest
       lift::reward_stabilization lift::apt)

lift_add_test(NAME lift_eval_tests TORCH
  SOURCES src/evaluator_test.cc src/calibrate_test.cc src/report_test.cc src/config_test.cc src/net_policy_test.cc
  DEPS lift::eval
  TIMEOUT 300)
