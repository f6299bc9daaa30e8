# actors/: the actor process. lift_actors_core: task sharing among actors and
# segment cutting (plain C++, no torch); lift_actors: the actor (acting with
# lift::policy, publishing over DDS); lift-actor: its main.
lift_add_library(NAME lift_actors_core
  SOURCES src/task_scheduler.cc src/segments.cc
  DEPS lift::common lift::proto lift::world lift::wire)

lift_add_test(NAME lift_actors_tests
  SOURCES src/task_scheduler_test.cc src/segments_test.cc
  DEPS lift::actors_core
  TIMEOUT 60)

lift_add_library(NAME lift_actors TORCH
  SOURCES src/actor.cc
  DEPS lift::actors_core lift::tasks lift::policy lift::dds lift::msgs lift::common_torch)

lift_add_binary(NAME lift-actor TORCH
  SOURCES main.cc
  DEPS lift::actors CLI11::CLI11)
