# Sanitizer and fuzzing builds (docs/testing.md "Sanitizers and fuzzing").
#
# LIFT_SANITIZE=address,undefined | thread   every target instrumented; the
#   suppressions for the uninstrumented libraries (libtorch, OpenBLAS,
#   Cyclone) are in tests/sanitizers/ and reach every test through the
#   *SAN_OPTIONS variables that ./deploy/lift test --sanitize sets.
# LIFT_FUZZ=ON   code instrumented for coverage (-fsanitize=fuzzer-no-link)
#   plus address,undefined; lift_add_fuzzer() targets and their ctest runs.
# Both need clang: GCC has no libFuzzer, and one compiler for every object
# keeps the sanitizer runtimes consistent.
if(LIFT_SANITIZE OR LIFT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "LIFT_SANITIZE / LIFT_FUZZ need clang: configure with "
                        "-DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ (./deploy/lift does)")
  endif()
endif()

set(LIFT_SANITIZER_FLAGS "")
if(LIFT_FUZZ)
  set(LIFT_SANITIZER_FLAGS -fsanitize=fuzzer-no-link,address,undefined)
elseif(LIFT_SANITIZE)
  set(LIFT_SANITIZER_FLAGS -fsanitize=${LIFT_SANITIZE})
endif()
if(LIFT_SANITIZER_FLAGS)
  # UBSan findings end the test instead of scrolling past; frame pointers
  # give whole stacks.
  list(APPEND LIFT_SANITIZER_FLAGS -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_compile_options(${LIFT_SANITIZER_FLAGS})
  add_link_options(${LIFT_SANITIZER_FLAGS})
  message(STATUS "sanitizers: ${LIFT_SANITIZER_FLAGS}")
endif()
# malloc and operator new belong to the sanitizer's runtime (address, thread):
# the tests that count or tune the allocator skip, saying so.
if(LIFT_FUZZ OR LIFT_SANITIZE MATCHES "address|thread")
  add_compile_definitions(LIFT_SANITIZED_MALLOC=1)
endif()

# lift_add_fuzzer(NAME lift_fuzz_foo SOURCES foo_fuzz.cc DEPS ... [TORCH]
#                 [SEEDS dir ...])   (seed directories relative to the repository root)
# A libFuzzer target (LLVMFuzzerTestOneInput), built only with LIFT_FUZZ, and
# a ctest test "<NAME>" that fuzzes for LIFT_FUZZ_SECONDS from the seed
# directories (read only; new inputs go to a scratch corpus in the build
# tree) and fails on any crash, leak, sanitizer report or timeout.
function(lift_add_fuzzer)
  if(NOT LIFT_FUZZ)
    return()
  endif()
  cmake_parse_arguments(L "TORCH" "NAME" "SOURCES;DEPS;SEEDS" ${ARGN})
  add_executable(${L_NAME} ${L_SOURCES})
  lift_register_target(${L_NAME})
  target_compile_options(${L_NAME} PRIVATE ${LIFT_WARNINGS})
  target_link_libraries(${L_NAME} PRIVATE ${L_DEPS} lift::testing)  # lift/testing/fuzz.h
  target_link_options(${L_NAME} PRIVATE -fsanitize=fuzzer)
  if(L_TORCH)
    lift_use_torch(${L_NAME})
  endif()
  set_property(GLOBAL APPEND PROPERTY LIFT_FUZZERS ${L_NAME})
  set(corpus ${CMAKE_BINARY_DIR}/fuzz-corpus/${L_NAME})
  file(MAKE_DIRECTORY ${corpus})
  set(seeds "")
  foreach(s ${L_SEEDS})
    list(APPEND seeds ${PROJECT_SOURCE_DIR}/${s})
  endforeach()
  # -timeout: one input may take at most 10 s; -rss_limit_mb bounds memory;
  # -max_len keeps the structured targets' inputs small enough to be fast.
  # A failing input is written to fuzz-artifacts/<NAME>-crash-<sha1>: add it
  # to the target's seed directory once fixed, so every later run checks it.
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz-artifacts)
  add_test(NAME ${L_NAME}
           COMMAND ${L_NAME} -max_total_time=${LIFT_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=4096
                   -max_len=65536 -print_final_stats=1 -artifact_prefix=${CMAKE_BINARY_DIR}/fuzz-artifacts/${L_NAME}-
                   ${corpus} ${seeds})
  set_tests_properties(${L_NAME} PROPERTIES LABELS fuzz TIMEOUT 600
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1;UBSAN_OPTIONS=print_stacktrace=1;OPENBLAS_NUM_THREADS=1;OMP_NUM_THREADS=1")
endfunction()

# The custom target `lift_fuzzers` builds every fuzzer (and only what they
# link): the fuzz build does not build the rest of the project.
function(lift_finish_fuzzers)
  if(NOT LIFT_FUZZ)
    return()
  endif()
  get_property(fuzzers GLOBAL PROPERTY LIFT_FUZZERS)
  add_custom_target(lift_fuzzers DEPENDS ${fuzzers})
  list(LENGTH fuzzers n)
  message(STATUS "fuzzers: ${n} (${fuzzers})")
endfunction()
