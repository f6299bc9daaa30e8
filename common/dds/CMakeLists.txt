# lift_dds: RAII C++ layer over the Cyclone DDS C API (see include/lift/dds).
file(READ ${PROJECT_SOURCE_DIR}/deploy/cyclonedds/localhost.xml LIFT_LOCALHOST_XML)
configure_file(default_config.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/lift/dds/default_config.h)

lift_add_library(NAME lift_dds
  SOURCES src/participant.cc src/topics.cc src/endpoint.cc src/checks.cc src/status_publisher.cc
  DEPS lift::common lift::msgs CycloneDDS::ddsc)
target_include_directories(lift_dds PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/include)
