# lift_dds: RAII C++ layer over the Cyclone DDS C API (see include/lift/dds).
file(READ ${PROJECT_SOURCE_DIR}/deploy/cyclonedds/localhost.xml LIFT_LOCALHOST_XML)
configure_file(default_config.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/lift/dds/default_config.h)

lift_add_library(NAME lift_dds
  SOURCES src/participant.cc src/topics.cc src/endpoint.cc src/checks.cc src/status_publisher.cc
          src/validating_reader.cc
  DEPS lift::common lift::msgs CycloneDDS::ddsc)
target_include_directories(lift_dds PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/include)

# Deterministic samples of every topic + JSON descriptions (probe, bench, tests).
add_library(lift_dds_probe_samples STATIC tools/probe_samples.cc tools/probe.cc
            tools/subprocess.cc tools/bench.cc)
add_library(lift::dds_probe_samples ALIAS lift_dds_probe_samples)
target_include_directories(lift_dds_probe_samples PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tools)
target_compile_options(lift_dds_probe_samples PRIVATE ${LIFT_WARNINGS})
target_link_libraries(lift_dds_probe_samples PUBLIC lift::dds nlohmann_json::nlohmann_json)

lift_add_binary(NAME lift-dds-probe SOURCES tools/probe/main.cc DEPS lift::dds_probe_samples)
lift_add_binary(NAME lift-bench-dds SOURCES tools/bench/main.cc DEPS lift::dds_probe_samples)

lift_add_test(NAME lift_dds_tests
  SOURCES src/topics_test.cc src/checks_test.cc src/seq_test.cc src/endpoint_test.cc
          src/validating_reader_test.cc src/participant_test.cc
  DEPS lift::dds_probe_samples
  TIMEOUT 120)
