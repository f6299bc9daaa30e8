# actors/: the embedded world (world/, its own library) and the actor
# process (lift_actors, lift-actor).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/world/CMakeLists.txt)
  add_subdirectory(world)
endif()

# Task sharing and segment cutting: plain C++, no torch.
lift_add_library(NAME lift_actors_core
  SOURCES src/tasks.cc src/segments.cc
  DEPS lift::common lift::proto lift::world)

lift_add_test(NAME lift_actors_tests
  SOURCES src/tasks_test.cc src/segments_test.cc
  DEPS lift::actors_core
  TIMEOUT 60)

# The actor process needs the policy (learner/policy, added later in the
# top-level order; CMake resolves the target at generation time).
if(EXISTS ${PROJECT_SOURCE_DIR}/learner/policy/CMakeLists.txt)
  lift_add_library(NAME lift_actors TORCH
    SOURCES src/actor.cc
    DEPS lift::actors_core lift::policy lift::dds lift::msgs lift::common_torch)
  lift_add_binary(NAME lift-actor TORCH
    SOURCES main.cc
    DEPS lift::actors CLI11::CLI11)
  # The shared torch PCH is built for a PIC library; -fPIC after -fPIE
  # matches it (GCC refuses to mix them: -Winvalid-pch).
  target_compile_options(lift-actor PRIVATE -fPIC)
endif()
