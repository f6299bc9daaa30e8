if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/world/CMakeLists.txt)
  add_subdirectory(world)
endif()
