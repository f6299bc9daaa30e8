# lift_common_torch: named libtorch tensors <-> bytes (tensor_blob.h).
lift_add_library(NAME lift_common_torch TORCH
  SOURCES src/tensor_blob.cc
  DEPS lift::common lift::proto)

lift_add_test(NAME lift_common_torch_tests TORCH
  SOURCES src/tensor_blob_test.cc
  DEPS lift::common_torch
  TIMEOUT 120)
