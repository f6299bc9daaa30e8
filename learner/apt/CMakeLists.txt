# lift_apt: APT's particle-based entropy reward, its VAE and trainer.
if(NOT TARGET lift_world)
  message(STATUS "learner/apt: lift::world not built yet, skipping lift_apt")
  return()
endif()

lift_add_library(NAME lift_apt TORCH
  SOURCES src/pbe.cc src/vae.cc src/intrinsic_reward.cc
  DEPS lift::common lift::common_torch lift::proto lift::world)
# apt_vlm's representation: the video-text model's image features.
if(TARGET lift_vlm)
  target_link_libraries(lift_apt PUBLIC lift::vlm)
  target_compile_definitions(lift_apt PRIVATE LIFT_APT_HAS_VLM=1)
endif()

lift_add_binary(NAME lift-apt TORCH
  SOURCES src/main.cc
  DEPS lift::apt lift::policy)

lift_add_test(NAME lift_apt_tests TORCH
  SOURCES src/pbe_test.cc src/vae_test.cc src/intrinsic_reward_test.cc
  DEPS lift::apt
  TIMEOUT 240)
