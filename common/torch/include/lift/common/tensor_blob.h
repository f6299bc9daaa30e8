// Named libtorch tensors <-> bytes (protobuf lift.blob.TensorSet) with
// dtype, shape and a content hash (hash.h) checked on load. Used by the
// Weights and Model samples and by checkpoint files.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <torch/torch.h>

#include "lift/common/status.h"

namespace lift {

using NamedTensors = std::vector<std::pair<std::string, torch::Tensor>>;

struct TensorBlob {
  std::string bytes;  // serialized TensorSet
  uint64_t content_hash = 0;
};

// Serializes tensors (moved to CPU, made contiguous) in the given order.
TensorBlob EncodeTensors(const NamedTensors& tensors, const std::map<std::string, std::string>& meta = {});
// Parses and verifies the hash; InvalidArgument on corruption or a bad
// dtype/shape/size. `meta` receives the metadata when non-null.
Result<NamedTensors> DecodeTensors(const void* data, size_t size, std::map<std::string, std::string>* meta = nullptr);

// Named parameters (or buffers) of a module, in registration order.
NamedTensors ModuleParameters(const torch::nn::Module& module, bool trainable_only);
// Copies `tensors` into the module's parameters and buffers by name; every
// name must exist with the same shape and dtype (InvalidArgument otherwise).
// With `require_all`, every module parameter must be present.
Status LoadIntoModule(const NamedTensors& tensors, torch::nn::Module* module, bool require_all);

// Atomic file write (temp + fsync + rename) and read of a blob.
void WriteBlobFile(const std::string& path, const TensorBlob& blob);
Result<NamedTensors> ReadBlobFile(const std::string& path, std::map<std::string, std::string>* meta = nullptr);

}  // namespace lift
