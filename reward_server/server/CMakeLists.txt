# lift_reward: the batched reward server core (+ synthetic segments for tests
# and the load generator lift-reward-load in tools/).
lift_add_library(NAME lift_reward TORCH
  SOURCES src/server.cc src/synthetic.cc
  DEPS lift::vlm lift::dds lift::common)
