# lift_apt: APT's particle-based entropy reward in the space of its VAE or of
# the video-text model's image features (apt_vlm), the VAE and its trainer
# (lift-apt in tools/).
lift_add_library(NAME lift_apt TORCH
  SOURCES src/pbe.cc src/vae.cc src/intrinsic_reward.cc
  DEPS lift::common lift::common_torch lift::proto lift::world lift::vlm)

lift_add_test(NAME lift_apt_tests TORCH
  SOURCES src/pbe_test.cc src/vae_test.cc src/intrinsic_reward_test.cc
  DEPS lift::apt
  TIMEOUT 240)
