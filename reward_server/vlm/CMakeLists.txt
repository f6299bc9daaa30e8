# lift_vlm: the video-text model interface, TinyClip, checkpoints, frame-once
# segment scoring. lift_vlm_train: captioned-clip data from the world's
# scripted agents, contrastive training, the quality report (lift-vlm).
lift_add_library(NAME lift_vlm TORCH
  SOURCES src/video_text_model.cc src/scoring.cc
  DEPS lift::common lift::common_torch lift::proto)

lift_add_test(NAME lift_vlm_tests TORCH
  SOURCES src/video_text_model_test.cc
  DEPS lift::vlm
  TIMEOUT 120)
# The shared torch PCH is built for a PIC library; executables compile with
# -fPIE, which GCC refuses to mix with it (-Winvalid-pch). -fPIC after -fPIE
# matches the PCH and still links as PIE.
if(TARGET lift_vlm_tests)
  target_compile_options(lift_vlm_tests PRIVATE -fPIC)
endif()
