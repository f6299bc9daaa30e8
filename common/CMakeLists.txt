configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/lift/common/version.h @ONLY)

lift_add_library(NAME lift_common
  SOURCES src/status.cc src/logging.cc src/config.cc src/cli.cc
          src/hash.cc src/files.cc src/metrics.cc src/progress.cc src/model_manifest.cc
  DEPS spdlog::spdlog fmt::fmt Threads::Threads CLI11::CLI11 protobuf::libprotobuf lift::proto)
target_include_directories(lift_common PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/include)

lift_add_test(NAME lift_common_tests
  SOURCES src/hash_test.cc src/files_test.cc src/metrics_test.cc src/progress_test.cc
          src/config_test.cc src/model_manifest_test.cc
  DEPS lift::common
  TIMEOUT 60)

# lift-models: manifests of the shipped model files (deploy/models/).
lift_add_binary(NAME lift-models SOURCES tools/lift_models_main.cc DEPS lift::common CLI11::CLI11)

add_subdirectory(dds)
add_subdirectory(testing)
add_subdirectory(torch)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/image/CMakeLists.txt)
  add_subdirectory(image)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/monitor/CMakeLists.txt)
  add_subdirectory(monitor)
endif()
