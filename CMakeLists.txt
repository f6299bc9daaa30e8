cmake_minimum_required(VERSION 3.25)
# C is needed: idlc generates C99 that must be compiled as C.
project(lift VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(LIFT_WERROR "Treat warnings in project code as errors" ON)
option(LIFT_BUILD_TESTS "Build the GoogleTest suites" ON)
option(LIFT_THREAD_SAFETY "clang only: check the lock annotations (-Wthread-safety)" OFF)
# The sanitizer and fuzzing builds (docs/testing.md): clang only, each in a
# build directory of its own (./deploy/lift test --sanitize LIST, --fuzz).
set(LIFT_SANITIZE "" CACHE STRING "clang sanitizers for every target, e.g. address,undefined or thread")
option(LIFT_FUZZ "clang only: build the libFuzzer targets (with address,undefined)" OFF)
set(LIFT_FUZZ_SECONDS 20 CACHE STRING "seconds each fuzzer runs as a ctest test")

find_package(Threads REQUIRED)
find_package(CycloneDDS 0.10 REQUIRED)
find_package(Protobuf REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(PNG REQUIRED)
find_package(GIF REQUIRED)
find_package(CURL REQUIRED)
find_package(PkgConfig REQUIRED)
# cpp-httplib ships only a pkg-config file in Debian.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# Debian's TorchConfig.cmake; it appends its own flags to CMAKE_CXX_FLAGS.
# Another libtorch (a CUDA build for a GPU reward server) is taken with
# -DCMAKE_PREFIX_PATH=/path/to/libtorch or -DTorch_DIR=.../share/cmake/Torch
# (docs/real_parts.md); it must use the C++11 ABI like Debian's C++ libraries.
find_package(Torch REQUIRED)
if(TORCH_CXX_FLAGS MATCHES "_GLIBCXX_USE_CXX11_ABI=0")
  message(FATAL_ERROR "libtorch at ${Torch_DIR} is a pre-C++11-ABI build; Debian's protobuf, spdlog and "
                      "gtest use the C++11 ABI: install the cxx11-abi libtorch (docs/real_parts.md)")
endif()
if(TORCH_CUDA_LIBRARIES)
  message(STATUS "libtorch ${Torch_VERSION} with CUDA: ${Torch_DIR}")
else()
  message(STATUS "libtorch ${Torch_VERSION}, CPU only: ${Torch_DIR}")
endif()
if(LIFT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(LiftHelpers)
include(LiftSanitizers)

add_subdirectory(msgs)
add_subdirectory(common)
add_subdirectory(actors)
add_subdirectory(reward_server)
add_subdirectory(proposer)
add_subdirectory(learner)
add_subdirectory(tools)
add_subdirectory(tests)
lift_check_layering()
lift_finish_fuzzers()
