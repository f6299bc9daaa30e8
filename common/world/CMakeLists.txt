# The embedded world: voxel world, renderer, scene description, scripted
# agents (library lift_world) and its tests; the lift-world tool is in tools/.
lift_add_library(NAME lift_world
  SOURCES
    src/action.cc
    src/counters.cc
    src/environment.cc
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

lift_add_test(NAME lift_world_tests
  SOURCES
    src/action_test.cc
    src/alloc_test.cc
    src/render_test.cc
    src/scripted_agent_test.cc
    src/world_test.cc
    src/lift_world_tool_test.cc
  DEPS lift::world lift::image lift::testing
  NEEDS lift-world
  TIMEOUT 120)
