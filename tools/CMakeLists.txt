# tools/: every binary that is not one of the four processes (those are
# actors/main.cc, proposer/main.cc, reward_server/main.cc, learner/main.cc).
# Each is a thin main over the libraries of the folders below it.

# The embedded world and models.
lift_add_binary(NAME lift-world SOURCES lift_world_main.cc
  DEPS lift::world lift::image lift::common CLI11::CLI11)
lift_add_binary(NAME lift-prior TORCH SOURCES lift_prior_main.cc DEPS lift::policy lift::eval)
lift_add_binary(NAME lift-vlm TORCH SOURCES lift_vlm_main.cc DEPS lift::vlm_train)
lift_add_binary(NAME lift-mineclip TORCH SOURCES lift_mineclip_main.cc DEPS lift::vlm)
lift_add_binary(NAME lift-apt TORCH SOURCES lift_apt_main.cc DEPS lift::apt lift::policy)
lift_add_binary(NAME lift-models SOURCES lift_models_main.cc DEPS lift::common CLI11::CLI11)

# Evaluation and benchmarks.
lift_add_binary(NAME lift-eval TORCH SOURCES lift_eval_main.cc DEPS lift::eval)
lift_add_binary(NAME lift-bench-ppo TORCH SOURCES lift_bench_ppo_main.cc DEPS lift::ppo)
lift_add_binary(NAME lift-reward-load TORCH SOURCES lift_reward_load_main.cc DEPS lift::reward)

# DDS: the probe (one topic's samples in and out), ddsperf comparison, monitor.
lift_add_binary(NAME lift-dds-probe SOURCES lift_dds_probe_main.cc DEPS lift::dds_probe_samples)
lift_add_binary(NAME lift-bench-dds SOURCES lift_bench_dds_main.cc DEPS lift::dds_probe_samples)
lift_add_binary(NAME lift-monitor SOURCES lift_monitor_main.cc
  DEPS lift::monitor lift::common lift::proto)
