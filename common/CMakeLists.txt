configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/lift/common/version.h @ONLY)

lift_add_library(NAME lift_common
  SOURCES src/status.cc src/logging.cc src/config.cc src/cli.cc
  DEPS spdlog::spdlog fmt::fmt Threads::Threads CLI11::CLI11 protobuf::libprotobuf lift::proto)
target_include_directories(lift_common PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/include)

add_subdirectory(dds)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/image/CMakeLists.txt)
  add_subdirectory(image)
endif()
