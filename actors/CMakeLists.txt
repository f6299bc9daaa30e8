# actors/: the actor process. lift_actors_core: task sharing among actors,
# segment cutting, ActorCore, the actor without DDS (behind ports, tested
# on in-memory ones); lift_segment_ledger: what it built, on disk;
# lift_actors: its DDS adapter; lift-actor: its main.

# What an actor built, written and had refused, on disk (no torch: the
# end-to-end suite reads it too).
lift_add_library(NAME lift_segment_ledger
  SOURCES src/segment_ledger.cc
  DEPS lift::common lift::wire)

lift_add_library(NAME lift_actors_core TORCH
  SOURCES src/task_scheduler.cc src/segments.cc src/actor_core.cc
  DEPS lift::common lift::proto lift::world lift::wire lift::tasks lift::policy lift::common_torch
       lift::bridge lift::segment_ledger)

lift_add_test(NAME lift_actors_tests TORCH
  SOURCES src/task_scheduler_test.cc src/segments_test.cc src/actor_core_test.cc src/segment_ledger_test.cc
  DEPS lift::actors_core
  TIMEOUT 120)

lift_add_library(NAME lift_actors TORCH
  SOURCES src/actor.cc
  DEPS lift::actors_core lift::dds lift::msgs)

lift_add_binary(NAME lift-actor TORCH
  SOURCES main.cc
  DEPS lift::actors CLI11::CLI11)
