# proposer/: the task proposer service (issue 5). See docs/proposer.md.
#
# lift_proposer          prompt, parser, builtin/openai/file backends, cache,
#                        proposer logic (no DDS, no world: unit-testable)
# lift_proposer_service  training start states (lift::world) and the DDS service
# lift-proposer          serve | precompute | parse | prompt | oracle

lift_add_library(NAME lift_proposer
  SOURCES src/prompt.cc src/parser.cc src/builtin.cc src/backend.cc src/openai_client.cc
          src/store.cc src/proposer.cc src/options.cc
  DEPS lift::common lift::proto
  PRIVATE_DEPS nlohmann_json::nlohmann_json CURL::libcurl)

lift_add_test(NAME lift_proposer_tests
  SOURCES src/prompt_test.cc src/parser_test.cc src/builtin_test.cc src/openai_client_test.cc
          src/store_test.cc src/proposer_test.cc
  DEPS lift::proposer nlohmann_json::nlohmann_json PkgConfig::HTTPLIB
  TIMEOUT 120)

# The service needs the world (scene descriptions of the training start
# states); it is built once lift::world exists.
if(TARGET lift::world)
  lift_add_library(NAME lift_proposer_service
    SOURCES src/training_scenes.cc src/service.cc
    DEPS lift::proposer lift::dds lift::world
    PRIVATE_DEPS nlohmann_json::nlohmann_json)

  lift_add_binary(NAME lift-proposer SOURCES main.cc
    DEPS lift::proposer_service lift::common nlohmann_json::nlohmann_json)

  lift_add_test(NAME lift_proposer_service_tests
    SOURCES src/training_scenes_test.cc src/service_test.cc
    DEPS lift::proposer_service lift::testing PkgConfig::HTTPLIB
    TIMEOUT 180 LABELS integration)
  add_dependencies(lift_proposer_service_tests lift-proposer)
else()
  message(STATUS "proposer: lift::world not available yet: lift-proposer is not built")
endif()
