# lift_common_torch: named libtorch tensors <-> bytes (tensor_blob.h) and the
# math libraries' threads as one setting (compute_threads.h).
lift_add_library(NAME lift_common_torch TORCH
  SOURCES src/tensor_blob.cc src/compute_threads.cc
  DEPS lift::common lift::proto)

lift_add_test(NAME lift_common_torch_tests TORCH
  SOURCES src/tensor_blob_test.cc src/compute_threads_test.cc
  DEPS lift::common_torch
  TIMEOUT 120)
if(TARGET lift_common_torch_tests)
  # The shared torch PCH is built by a static library (-fPIC); an executable
  # gets -fPIE, which GCC refuses to combine with it. -fPIC (last wins) is
  # valid for a PIE link. (Belongs in lift_use_torch; see docs/dds.md notes.)
  target_compile_options(lift_common_torch_tests PRIVATE -fPIC)
endif()

lift_add_fuzzer(NAME lift_fuzz_tensor_blob TORCH SOURCES src/tensor_blob_fuzz.cc DEPS lift::common_torch
  SEEDS tests/fuzz/seeds/tensor_blob)
