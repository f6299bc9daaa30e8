# reward_server/: the video-text reward model (vlm/), the batched reward
# server core (server/) and the lift-reward process. Stabilization, which the
# learner applies, is in common/stabilization. See docs/reward.md.
add_subdirectory(vlm)
add_subdirectory(server)

lift_add_binary(NAME lift-reward TORCH
  SOURCES main.cc
  DEPS lift::reward)
