# proposer/: the task proposer service (issue 5). See docs/proposer.md.
#
# lift_proposer          prompt, parser, builtin/openai/file backends, cache,
#                        proposer logic (no DDS: unit-testable)
# lift_proposer_service  scenes of the training start states and the DDS service
# lift-proposer          serve | precompute | parse | prompt | oracle

lift_add_library(NAME lift_proposer
  SOURCES src/prompt.cc src/parser.cc src/builtin.cc src/backend.cc src/openai_client.cc
          src/store.cc src/proposer.cc src/options.cc
  DEPS lift::common lift::proto lift::tasks
  PRIVATE_DEPS nlohmann_json::nlohmann_json CURL::libcurl)

lift_add_test(NAME lift_proposer_tests
  SOURCES src/prompt_test.cc src/parser_test.cc src/builtin_test.cc src/openai_client_test.cc
          src/store_test.cc src/proposer_test.cc
  DEPS lift::proposer nlohmann_json::nlohmann_json PkgConfig::HTTPLIB
  TIMEOUT 120)

lift_add_fuzzer(NAME lift_fuzz_reply SOURCES src/parser_fuzz.cc DEPS lift::proposer
  SEEDS tests/fuzz/seeds/reply)

lift_add_library(NAME lift_proposer_service
  SOURCES src/training_scenes.cc src/service.cc
  DEPS lift::proposer lift::dds lift::world lift::tasks
  PRIVATE_DEPS nlohmann_json::nlohmann_json)

lift_add_binary(NAME lift-proposer SOURCES main.cc
  DEPS lift::proposer_service lift::common nlohmann_json::nlohmann_json)

lift_add_test(NAME lift_proposer_service_tests
  SOURCES src/training_scenes_test.cc src/service_test.cc
  DEPS lift::proposer_service lift::testing PkgConfig::HTTPLIB
  NEEDS lift-proposer
  TIMEOUT 180 LABELS integration)
