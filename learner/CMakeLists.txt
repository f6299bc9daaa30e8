# learner/: policy (policy/), PPO core (ppo/), baselines' intrinsic rewards
# (apt/), zero-shot evaluation (eval/), and the learner process.
# Order matters: each sub-library may use the ones before it.
foreach(sub policy ppo apt eval)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
