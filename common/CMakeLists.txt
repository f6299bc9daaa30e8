# common/: everything more than one process uses. lift_common (status,
# logging, config, CLI, hashing, files, metrics, progress, model manifests)
# and one library per shared component, in dependency order.
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/lift/common/version.h @ONLY)

lift_add_library(NAME lift_common
  SOURCES src/status.cc src/logging.cc src/config.cc src/cli.cc
          src/hash.cc src/files.cc src/metrics.cc src/progress.cc src/model_manifest.cc
          src/stop.cc src/strings.cc src/workers.cc src/tensor_set.cc src/drop_log.cc src/process.cc
  DEPS spdlog::spdlog fmt::fmt Threads::Threads CLI11::CLI11 protobuf::libprotobuf lift::proto)
target_include_directories(lift_common PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/include)

lift_add_test(NAME lift_common_tests
  SOURCES src/hash_test.cc src/files_test.cc src/metrics_test.cc src/progress_test.cc
          src/config_test.cc src/model_manifest_test.cc src/workers_test.cc src/batch_queue_test.cc
          src/ports_test.cc src/process_test.cc
  DEPS lift::common
  TIMEOUT 60)

add_subdirectory(testing)        # child processes for the multi-process suites
add_subdirectory(dds)            # RAII over Cyclone DDS, topics, checks, probe samples
add_subdirectory(torch)          # tensor blobs
add_subdirectory(image)          # PNG / GIF
add_subdirectory(monitor)        # generic DDS observer
add_subdirectory(world)          # the embedded world and its scripted agents
add_subdirectory(bridge)         # environments in another process (MineDojo)
add_subdirectory(tasks)          # start states and task ids
add_subdirectory(stabilization)  # the paper's Eq. 2 and its calibration
add_subdirectory(policy)         # the adapter policy, acting, the behaviour prior

# Fuzz targets (LIFT_FUZZ builds only; cmake/LiftSanitizers.cmake).
lift_add_fuzzer(NAME lift_fuzz_config SOURCES src/config_fuzz.cc DEPS lift::common
  SEEDS deploy/configs tests/fuzz/seeds/config)
lift_add_fuzzer(NAME lift_fuzz_model_manifest SOURCES src/model_manifest_fuzz.cc DEPS lift::common
  SEEDS tests/fuzz/seeds/model_manifest)
