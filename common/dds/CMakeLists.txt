# lift_dds: RAII C++ layer over the Cyclone DDS C API (see include/lift/dds).
file(READ ${PROJECT_SOURCE_DIR}/deploy/cyclonedds/localhost.xml LIFT_LOCALHOST_XML)
configure_file(default_config.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/lift/dds/default_config.h)

# lift_wire: the codec of every message (wire.h), plain values <-> samples;
# no DDS entities, so the plain-C++ cores (segment cutting) can use it.
lift_add_library(NAME lift_wire
  SOURCES src/wire.cc
  DEPS lift::msgs)

lift_add_library(NAME lift_dds
  SOURCES src/participant.cc src/topics.cc src/endpoint.cc src/checks.cc src/status_publisher.cc
  DEPS lift::common lift::msgs lift::wire CycloneDDS::ddsc)
target_include_directories(lift_dds PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/include)

# probe/: deterministic samples of every topic + JSON descriptions, the probe
# and the ddsperf comparison (lift-dds-probe, lift-bench-dds, the tests).
add_library(lift_dds_probe_samples STATIC probe/probe_samples.cc probe/probe.cc
            probe/subprocess.cc probe/bench.cc)
add_library(lift::dds_probe_samples ALIAS lift_dds_probe_samples)
lift_register_target(lift_dds_probe_samples)
target_include_directories(lift_dds_probe_samples PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/probe)
target_compile_options(lift_dds_probe_samples PRIVATE ${LIFT_WARNINGS})
target_link_libraries(lift_dds_probe_samples PUBLIC lift::dds nlohmann_json::nlohmann_json)

lift_add_test(NAME lift_dds_tests
  SOURCES src/topics_test.cc src/checks_test.cc src/seq_test.cc src/endpoint_test.cc
          src/validating_reader_test.cc src/participant_test.cc src/wire_test.cc
  DEPS lift::dds_probe_samples
  TIMEOUT 120)
