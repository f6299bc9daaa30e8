# learner/: policy (policy/), PPO core (ppo/), and the learner process.
foreach(sub policy ppo)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
