# Cross-component tests, one folder each. The known folders come first (in
# this order); any other folder with a CMakeLists.txt is added after them,
# so a component owner can add tests/<name>/ without editing this file.
set(LIFT_TEST_DIRS dds e2e launch netns proposer reward)
file(GLOB LIFT_TEST_CHILDREN RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT LIFT_TEST_CHILDREN)
foreach(child ${LIFT_TEST_CHILDREN})
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${child} AND NOT child IN_LIST LIFT_TEST_DIRS)
    list(APPEND LIFT_TEST_DIRS ${child})
  endif()
endforeach()
foreach(dir ${LIFT_TEST_DIRS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
