# The embedded world: voxel world, renderer, scene description, scripted
# agents (library lift_world), the lift-world tool and its tests.
lift_add_library(NAME lift_world
  SOURCES
    src/action.cc
    src/counters.cc
    src/items.cc
    src/ray.cc
    src/render.cc
    src/scene.cc
    src/scripted_agent.cc
    src/setup.cc
    src/sprites.cc
    src/terrain.cc
    src/world.cc
  DEPS lift::common)
target_compile_options(lift_world PRIVATE -O3)

lift_add_binary(NAME lift-world
  SOURCES tools/lift_world_main.cc
  DEPS lift::world lift::image lift::common CLI11::CLI11)

lift_add_test(NAME lift_world_tests
  SOURCES
    src/action_test.cc
    src/alloc_test.cc
    src/render_test.cc
    src/scripted_agent_test.cc
    src/world_test.cc
    tools/lift_world_tool_test.cc
  DEPS lift::world lift::image lift::testing
  TIMEOUT 120)
if(TARGET lift_world_tests)
  add_dependencies(lift_world_tests lift-world)  # the tool tests run the binary
endif()
