# Cross-component tests. Each folder is added when it exists (other
# components create theirs).
foreach(dir dds e2e proposer reward launch netns)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
