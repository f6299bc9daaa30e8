// The wire format of tensor blobs without libtorch: the content hash of a
// lift.blob.TensorSet, and forged sets for tests and fault injection.
// lift/common/tensor_blob.h encodes and decodes real tensors with it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace lift {
namespace blob {
class TensorSet;
}

// Hash over every record's name, dtype, shape and data, length-prefixed so
// ("ab","c") and ("a","bc") differ. Stored in TensorSet.content_hash.
uint64_t TensorSetHash(const blob::TensorSet& set);

// A serialized TensorSet of one record exactly as given (any dtype name,
// shape and data, e.g. a shape whose product overflows) with a correct
// content hash: what a forger who knows the format can send. Used by the
// decoding tests and by lift-dds-probe's poison samples.
std::string ForgedTensorSet(const std::string& name, const std::string& dtype, const std::vector<int64_t>& shape,
                            const std::string& data);

}  // namespace lift
