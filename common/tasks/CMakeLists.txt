# lift_tasks: the run's training start states and the task id
# "<setup>/<world_seed>" every process spells the same way (tasks.h).
lift_add_library(NAME lift_tasks
  SOURCES src/tasks.cc
  DEPS lift::common lift::proto lift::world)

lift_add_test(NAME lift_tasks_tests
  SOURCES src/tasks_test.cc
  DEPS lift::tasks
  TIMEOUT 60)
