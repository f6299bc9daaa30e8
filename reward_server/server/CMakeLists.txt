# lift_reward: the batched reward server core (+ synthetic segments for tests
# and the load generator); lift-reward: the server; lift-reward-load: load
# generator and reward sink for the benchmark and tests.
lift_add_library(NAME lift_reward TORCH
  SOURCES src/server.cc src/synthetic.cc
  DEPS lift::vlm lift::dds lift::common)

lift_add_binary(NAME lift-reward TORCH
  SOURCES src/main.cc
  DEPS lift::reward)

lift_add_binary(NAME lift-reward-load TORCH
  SOURCES src/load_main.cc
  DEPS lift::reward)
