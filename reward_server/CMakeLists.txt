# reward_server: the video-text reward model (vlm/), reward stabilization
# (stabilization/, no torch: the learner links it) and the batched reward
# server (server/). See docs/reward.md.
add_subdirectory(stabilization)
add_subdirectory(vlm)
add_subdirectory(server)
