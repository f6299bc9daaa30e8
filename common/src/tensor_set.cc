#include "lift/common/tensor_set.h"

#include "lift/common/hash.h"
#include "tensor_blob.pb.h"

namespace lift {
namespace {

void HashField(Hasher* hasher, const std::string& bytes) {
  const uint64_t n = bytes.size();
  hasher->Update(&n, sizeof(n));
  hasher->Update(bytes.data(), bytes.size());
}

}  // namespace

uint64_t TensorSetHash(const blob::TensorSet& set) {
  Hasher hasher;
  const uint64_t count = static_cast<uint64_t>(set.tensors_size());
  hasher.Update(&count, sizeof(count));
  for (const blob::TensorRecord& record : set.tensors()) {
    HashField(&hasher, record.name());
    HashField(&hasher, record.dtype());
    const uint64_t dims = static_cast<uint64_t>(record.shape_size());
    hasher.Update(&dims, sizeof(dims));
    for (int64_t d : record.shape()) hasher.Update(&d, sizeof(d));
    HashField(&hasher, record.data());
  }
  return hasher.Digest();
}

std::string ForgedTensorSet(const std::string& name, const std::string& dtype, const std::vector<int64_t>& shape,
                            const std::string& data) {
  blob::TensorSet set;
  blob::TensorRecord* record = set.add_tensors();
  record->set_name(name);
  record->set_dtype(dtype);
  for (int64_t d : shape) record->add_shape(d);
  record->set_data(data);
  set.set_content_hash(TensorSetHash(set));
  return set.SerializeAsString();
}

}  // namespace lift
