// libFuzzer target: DecodeTensors, the decoder every Weights and Model
// sample and every checkpoint file goes through, on bytes from anyone.
//
// The first byte picks how the rest is used:
//   0  the raw bytes (what a corrupted or forged sample is)
//   1  parsed as a TensorSet, its content hash recomputed: a forger who
//      knows the format gets past the hash check to the record checks
//   2  a TensorSet built field by field (dtype from the known names, any
//      shape, any data) with a correct hash: reaches the shape and size
//      checks from an empty corpus
// Properties: decoding never throws or crashes; a decoded set has exactly
// numel * element size bytes per record, and re-encoding it decodes to the
// same names, dtypes, shapes and bytes.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include "lift/common/tensor_blob.h"
#include "lift/common/tensor_set.h"
#include "lift/testing/fuzz.h"
#include "tensor_blob.pb.h"

namespace {

using lift::testing::Require;

constexpr const char* kDtypeNames[] = {"float32", "float64", "float16", "bfloat16", "int64",     "int32",
                                       "int16",   "int8",    "uint8",   "bool",     "complex64", ""};

std::string BuildSet(FuzzedDataProvider& in) {
  lift::blob::TensorSet set;
  const int records = in.ConsumeIntegralInRange(0, 4);
  for (int i = 0; i < records; ++i) {
    auto* r = set.add_tensors();
    r->set_name(in.ConsumeRandomLengthString(24));
    r->set_dtype(in.PickValueInArray(kDtypeNames));
    const int dims = in.ConsumeIntegralInRange(0, 8);
    for (int d = 0; d < dims; ++d) {
      // Mostly small dimensions (so some records are consistent), sometimes
      // anything (negative, huge, products that wrap around).
      r->add_shape(in.ConsumeBool() ? in.ConsumeIntegralInRange<int64_t>(0, 8) : in.ConsumeIntegral<int64_t>());
    }
    r->set_data(in.ConsumeRandomLengthString(512));
  }
  if (in.ConsumeBool()) (*set.mutable_meta())[in.ConsumeRandomLengthString(16)] = in.ConsumeRandomLengthString(16);
  set.set_content_hash(lift::TensorSetHash(set));
  return set.SerializeAsString();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const uint8_t mode = data[0] % 3;
  std::string bytes;
  if (mode == 0) {
    bytes.assign(reinterpret_cast<const char*>(data + 1), size - 1);
  } else if (mode == 1) {
    lift::blob::TensorSet set;
    if (!set.ParseFromArray(data + 1, static_cast<int>(size - 1))) return 0;
    set.set_content_hash(lift::TensorSetHash(set));
    bytes = set.SerializeAsString();
  } else {
    FuzzedDataProvider in(data + 1, size - 1);
    bytes = BuildSet(in);
  }

  std::map<std::string, std::string> meta;
  lift::Result<lift::NamedTensors> decoded = lift::DecodeTensors(bytes.data(), bytes.size(), &meta);
  if (!decoded.ok()) return 0;

  lift::blob::TensorSet original;
  Require(original.ParseFromString(bytes), "a decoded blob parses");
  Require(static_cast<int>(decoded->size()) == original.tensors_size(), "one tensor per record");
  for (size_t i = 0; i < decoded->size(); ++i) {
    const torch::Tensor& t = (*decoded)[i].second;
    Require(static_cast<size_t>(t.numel()) * t.element_size() == original.tensors(static_cast<int>(i)).data().size(),
            "a decoded tensor holds exactly its record's bytes");
  }
  const lift::TensorBlob again = lift::EncodeTensors(*decoded, meta);
  lift::Result<lift::NamedTensors> round = lift::DecodeTensors(again.bytes.data(), again.bytes.size());
  Require(round.ok(), "a re-encoded set decodes");
  Require(round->size() == decoded->size(), "re-encoding keeps every tensor");
  for (size_t i = 0; i < round->size(); ++i) {
    const torch::Tensor& a = (*decoded)[i].second;
    const torch::Tensor& b = (*round)[i].second;
    Require((*decoded)[i].first == (*round)[i].first, "names survive");
    Require(a.scalar_type() == b.scalar_type() && a.sizes() == b.sizes(), "dtypes and shapes survive");
    const size_t n = static_cast<size_t>(a.numel()) * a.element_size();
    Require(n == 0 || std::memcmp(a.data_ptr(), b.data_ptr(), n) == 0, "bytes survive");
  }
  return 0;
}
