# lift_vlm: the video-text model interface, TinyClip, checkpoints, frame-once
# segment scoring. lift_vlm_train: captioned-clip data from the world's
# scripted agents, contrastive training, the quality report (the lift-vlm
# tool in tools/: train, report, init, bench).
# MineCLIP (mineclip.h) reads CLIP's gzip BPE vocabulary with zlib.
find_package(ZLIB REQUIRED)
lift_add_library(NAME lift_vlm TORCH
  SOURCES src/video_text_model.cc src/scoring.cc src/mineclip.cc src/clip_tokenizer.cc
          src/torch_checkpoint.cc
  DEPS lift::common lift::common_torch lift::proto
  PRIVATE_DEPS ZLIB::ZLIB)

lift_add_library(NAME lift_vlm_train TORCH
  SOURCES src/captions.cc src/clip_data.cc src/train.cc src/report.cc
  DEPS lift::vlm lift::world lift::policy lift::reward_stabilization lift::common)

lift_add_test(NAME lift_vlm_tests TORCH
  SOURCES src/video_text_model_test.cc src/clip_data_test.cc
  DEPS lift::vlm lift::vlm_train
  TIMEOUT 120)

# MineCLIP against an independent Python implementation
# (tests/mineclip/mineclip_reference.py, Debian's python3-torch).
lift_add_test(NAME lift_mineclip_tests TORCH
  SOURCES src/mineclip_test.cc src/clip_tokenizer_test.cc src/torch_checkpoint_test.cc
  DEPS lift::vlm nlohmann_json::nlohmann_json
  TIMEOUT 300)
