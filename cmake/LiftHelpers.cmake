# Helpers shared by every component folder. One library per component
# (lift_add_library), one thin binary per role (lift_add_binary), one
# GoogleTest executable per component (lift_add_test).

set(LIFT_WARNINGS -Wall -Wextra -Wno-unused-parameter)
if(LIFT_WERROR)
  list(APPEND LIFT_WARNINGS -Werror)
endif()
# The optional lock-discipline build: clang checks GUARDED_BY / REQUIRES
# (lift/common/thread_annotations.h). Other compilers ignore the option.
if(LIFT_THREAD_SAFETY AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  list(APPEND LIFT_WARNINGS -Wthread-safety -Werror=thread-safety)
elseif(LIFT_THREAD_SAFETY)
  message(WARNING "LIFT_THREAD_SAFETY needs clang (-DCMAKE_CXX_COMPILER=clang++); ignored for ${CMAKE_CXX_COMPILER_ID}")
endif()

# Precompiled libtorch header, shared by every target that uses torch: the
# single biggest win for build time on a 2-core machine.
set(LIFT_TORCH_PCH_TARGET "" CACHE INTERNAL "")

function(lift_use_torch target)
  target_link_libraries(${target} PUBLIC ${TORCH_LIBRARIES})
  # The shared PCH is built for a PIC library; executables default to -fPIE
  # and GCC would refuse the PCH (-Winvalid-pch): compile them PIC, which
  # links fine into a PIE.
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "EXECUTABLE")
    target_compile_options(${target} PRIVATE -fPIC)
  endif()
  target_compile_options(${target} PRIVATE -Wno-error=deprecated-declarations)
  if(LIFT_TORCH_PCH_TARGET STREQUAL "")
    target_precompile_headers(${target} PRIVATE <torch/torch.h>)
    set(LIFT_TORCH_PCH_TARGET ${target} CACHE INTERNAL "")
  else()
    target_precompile_headers(${target} REUSE_FROM ${LIFT_TORCH_PCH_TARGET})
  endif()
endfunction()

# lift_add_library(NAME lift_foo SOURCES a.cc b.cc [DEPS ...] [PRIVATE_DEPS ...] [TORCH])
function(lift_add_library)
  cmake_parse_arguments(L "TORCH" "NAME" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${L_NAME} STATIC ${L_SOURCES})
  lift_register_target(${L_NAME})
  string(REPLACE "lift_" "" short ${L_NAME})
  add_library(lift::${short} ALIAS ${L_NAME})
  target_include_directories(${L_NAME} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_compile_options(${L_NAME} PRIVATE ${LIFT_WARNINGS})
  target_link_libraries(${L_NAME} PUBLIC ${L_DEPS} PRIVATE ${L_PRIVATE_DEPS})
  if(L_TORCH)
    lift_use_torch(${L_NAME})
  endif()
endfunction()

# lift_add_binary(NAME lift-foo SOURCES main.cc DEPS ... [TORCH])
function(lift_add_binary)
  cmake_parse_arguments(L "TORCH" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${L_NAME} ${L_SOURCES})
  lift_register_target(${L_NAME})
  target_compile_options(${L_NAME} PRIVATE ${LIFT_WARNINGS})
  target_link_libraries(${L_NAME} PRIVATE ${L_DEPS})
  if(L_TORCH)
    lift_use_torch(${L_NAME})
  endif()
endfunction()

# What every test process gets: where the sources and the binaries are, one
# BLAS/OpenMP thread (the suites run side by side).
set(LIFT_TEST_ENVIRONMENT
    "LIFT_SOURCE_DIR=${PROJECT_SOURCE_DIR};LIFT_BIN_DIR=${CMAKE_BINARY_DIR}/bin;OPENBLAS_NUM_THREADS=1;OMP_NUM_THREADS=1")

# lift_add_test(NAME lift_foo_tests SOURCES a_test.cc DEPS ... [TORCH] [LABELS ...]
#               [NEEDS binary ...] [TIMEOUT s] [SERIAL])
# Registers every TEST with ctest (gtest_discover_tests), each with a timeout.
# NEEDS: the binaries the tests run as child processes (built before it).
function(lift_add_test)
  if(NOT LIFT_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(L "TORCH;SERIAL" "NAME;TIMEOUT" "SOURCES;DEPS;LABELS;NEEDS" ${ARGN})
  if(NOT L_TIMEOUT)
    set(L_TIMEOUT 300)
  endif()
  add_executable(${L_NAME} ${L_SOURCES})
  lift_register_target(${L_NAME})
  if(L_NEEDS)
    add_dependencies(${L_NAME} ${L_NEEDS})
  endif()
  target_compile_options(${L_NAME} PRIVATE ${LIFT_WARNINGS})
  target_link_libraries(${L_NAME} PRIVATE ${L_DEPS} GTest::gtest GTest::gtest_main)
  if(L_TORCH)
    lift_use_torch(${L_NAME})
  endif()
  set(props TIMEOUT ${L_TIMEOUT})
  if(L_LABELS)
    list(APPEND props LABELS "${L_LABELS}")
  endif()
  if(L_SERIAL)
    list(APPEND props RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${L_NAME} DISCOVERY_TIMEOUT 60 TEST_LIST ${L_NAME}_TESTS
                       PROPERTIES ${props})
  # gtest_discover_tests cannot pass a list-valued ENVIRONMENT through
  # PROPERTIES (its semicolons split it), so set it from an include file
  # that ctest reads after the discovered tests.
  set(env_file ${CMAKE_CURRENT_BINARY_DIR}/${L_NAME}_env.cmake)
  file(WRITE ${env_file}
    "if(${L_NAME}_TESTS)\n"
    "  set_tests_properties(\${${L_NAME}_TESTS} PROPERTIES ENVIRONMENT\n"
    "    \"${LIFT_TEST_ENVIRONMENT}\")\n"
    "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${env_file})
endfunction()

# lift_add_shell_test(NAME lift_foo_test SCRIPT path.sh TIMEOUT s LABELS ...
#                     [SERIAL] [SKIP_RETURN_CODE c])
# A test that runs a script of tests/ (over the prebuilt binaries), with the
# environment of every test.
function(lift_add_shell_test)
  if(NOT LIFT_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(L "SERIAL" "NAME;SCRIPT;TIMEOUT;SKIP_RETURN_CODE" "LABELS" ${ARGN})
  add_test(NAME ${L_NAME} COMMAND ${L_SCRIPT})
  # ENVIRONMENT is a list: a call of its own (in a props list it would split).
  set_tests_properties(${L_NAME} PROPERTIES ENVIRONMENT "${LIFT_TEST_ENVIRONMENT}")
  set(props TIMEOUT ${L_TIMEOUT} LABELS "${L_LABELS}")
  if(L_SERIAL)
    list(APPEND props RUN_SERIAL TRUE)
  endif()
  if(DEFINED L_SKIP_RETURN_CODE)
    list(APPEND props SKIP_RETURN_CODE ${L_SKIP_RETURN_CODE})
  endif()
  set_tests_properties(${L_NAME} PROPERTIES ${props})
endfunction()

# --- Layering: no dependency runs from a lower folder up ---------------------
# msgs -> common -> actors -> proposer | reward_server -> learner -> tools |
# tests. A target may use targets of its own top-level folder or of a lower
# layer; proposer and reward_server may not use each other.
# lift_check_layering() (end of the top-level CMakeLists.txt) fails the
# configure step naming the offending link.
function(lift_register_target target)
  set_property(GLOBAL APPEND PROPERTY LIFT_TARGETS ${target})
endfunction()

function(lift_folder_layer target out_top out_layer)
  get_target_property(dir ${target} SOURCE_DIR)
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR} ${dir})
  string(REGEX MATCH "^[^/]+" top "${rel}")
  set(layers msgs 0 common 1 actors 2 proposer 3 reward_server 3 learner 4 tools 5 tests 5)
  list(FIND layers "${top}" i)
  if(i EQUAL -1)
    message(FATAL_ERROR "layering: target ${target} lives in ${rel}, which is not a known top-level folder")
  endif()
  math(EXPR j "${i} + 1")
  list(GET layers ${j} layer)
  set(${out_top} ${top} PARENT_SCOPE)
  set(${out_layer} ${layer} PARENT_SCOPE)
endfunction()

function(lift_check_layering)
  get_property(targets GLOBAL PROPERTY LIFT_TARGETS)
  set(checked 0)
  foreach(t ${targets})
    lift_folder_layer(${t} top layer)
    get_target_property(deps ${t} LINK_LIBRARIES)
    if(NOT deps)
      continue()
    endif()
    foreach(d ${deps})
      if(NOT TARGET ${d})
        continue()
      endif()
      get_target_property(real ${d} ALIASED_TARGET)
      if(NOT real)
        set(real ${d})
      endif()
      if(NOT real IN_LIST targets)
        continue()  # a system library
      endif()
      lift_folder_layer(${real} dtop dlayer)
      if(NOT dtop STREQUAL top AND NOT dlayer LESS layer)
        message(FATAL_ERROR "layering: ${t} (${top}/) links ${real} (${dtop}/): a dependency may only run "
                            "down (msgs -> common -> actors -> proposer | reward_server -> learner -> tools)")
      endif()
      math(EXPR checked "${checked} + 1")
    endforeach()
  endforeach()
  list(LENGTH targets n)
  message(STATUS "layering: ${n} targets, ${checked} links between them, all downward")
endfunction()
