# lift_ppo: episodes, GAE per episode, the PPO trainer; lift-bench-ppo.
lift_add_library(NAME lift_ppo TORCH
  SOURCES src/episode.cc src/ppo.cc
  DEPS lift::policy)

lift_add_binary(NAME lift-bench-ppo TORCH
  SOURCES src/bench_main.cc
  DEPS lift::ppo)

lift_add_test(NAME lift_ppo_tests TORCH
  SOURCES src/gae_test.cc src/ppo_test.cc
  DEPS lift::ppo
  TIMEOUT 180)

# See learner/policy/CMakeLists.txt: executables reuse the -fPIC torch PCH.
foreach(t lift-bench-ppo lift_ppo_tests)
  if(TARGET ${t})
    target_compile_options(${t} PRIVATE -fPIC)
  endif()
endforeach()
