#include "lift/common/tensor_blob.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>

#include <cstring>
#include <unordered_map>

#include "lift/common/files.h"
#include "lift/common/hash.h"
#include "lift/common/tensor_set.h"
#include "tensor_blob.pb.h"

namespace lift {
namespace {

struct DtypeInfo {
  const char* name;
  torch::Dtype dtype;
};

constexpr DtypeInfo kDtypes[] = {
    {"float32", torch::kFloat32},   {"float64", torch::kFloat64}, {"float16", torch::kFloat16},
    {"bfloat16", torch::kBFloat16}, {"int64", torch::kInt64},     {"int32", torch::kInt32},
    {"int16", torch::kInt16},       {"int8", torch::kInt8},       {"uint8", torch::kUInt8},
    {"bool", torch::kBool},
};

const char* DtypeName(torch::Dtype dtype) {
  for (const DtypeInfo& info : kDtypes) {
    if (info.dtype == dtype) return info.name;
  }
  return nullptr;
}

bool DtypeFromName(const std::string& name, torch::Dtype* dtype) {
  for (const DtypeInfo& info : kDtypes) {
    if (name == info.name) {
      *dtype = info.dtype;
      return true;
    }
  }
  return false;
}

std::string ShapeString(const std::vector<int64_t>& shape) {
  std::string out = "[";
  for (size_t i = 0; i < shape.size(); ++i) out += (i ? "," : "") + std::to_string(shape[i]);
  return out + "]";
}

}  // namespace

TensorBlob EncodeTensors(const NamedTensors& tensors, const std::map<std::string, std::string>& meta) {
  blob::TensorSet set;
  for (const auto& [name, tensor] : tensors) {
    const torch::Tensor t = tensor.detach().to(torch::kCPU).contiguous();
    const char* dtype = DtypeName(t.scalar_type());
    if (dtype == nullptr) {
      throw std::invalid_argument("EncodeTensors: tensor '" + name + "' has unsupported dtype " +
                                  std::string(c10::toString(t.scalar_type())));
    }
    blob::TensorRecord* record = set.add_tensors();
    record->set_name(name);
    record->set_dtype(dtype);
    for (int64_t d : t.sizes()) record->add_shape(d);
    record->set_data(static_cast<const char*>(t.data_ptr()), t.numel() * t.element_size());
  }
  for (const auto& [key, value] : meta) (*set.mutable_meta())[key] = value;
  TensorBlob blob;
  blob.content_hash = TensorSetHash(set);
  set.set_content_hash(blob.content_hash);
  // Deterministic: protobuf writes map entries (the meta) in a per-process
  // order otherwise, and the same model would give other file bytes (the
  // shipped models' manifests hash the file).
  {
    google::protobuf::io::StringOutputStream out(&blob.bytes);
    google::protobuf::io::CodedOutputStream coded(&out);
    coded.SetSerializationDeterministic(true);
    if (!set.SerializeToCodedStream(&coded)) throw std::runtime_error("EncodeTensors: serialization failed");
  }
  return blob;
}

Result<NamedTensors> DecodeTensors(const void* data, size_t size, std::map<std::string, std::string>* meta) {
  blob::TensorSet set;
  if (size > static_cast<size_t>(INT32_MAX) || !set.ParseFromArray(data, static_cast<int>(size))) {
    return Status::InvalidArgument("tensor blob: " + std::to_string(size) +
                                   " bytes are not a TensorSet (corrupted or truncated)");
  }
  if (!set.has_content_hash()) return Status::InvalidArgument("tensor blob: no content hash");
  const uint64_t computed = TensorSetHash(set);
  if (computed != set.content_hash()) {
    return Status::InvalidArgument("tensor blob: content hash mismatch (stored " + HashHex(set.content_hash()) +
                                   ", computed " + HashHex(computed) + "): corrupted data");
  }
  NamedTensors out;
  out.reserve(static_cast<size_t>(set.tensors_size()));
  for (const blob::TensorRecord& record : set.tensors()) {
    torch::Dtype dtype;
    if (!DtypeFromName(record.dtype(), &dtype)) {
      return Status::InvalidArgument("tensor blob: '" + record.name() + "' has unknown dtype '" + record.dtype() + "'");
    }
    std::vector<int64_t> shape(record.shape().begin(), record.shape().end());
    uint64_t numel = 1;
    for (int64_t d : shape) {
      if (d < 0) {
        return Status::InvalidArgument("tensor blob: '" + record.name() + "' has negative shape " + ShapeString(shape));
      }
      // Checked: a forged shape whose product wraps around would pass the
      // size comparison below and make torch::empty allocate the impossible.
      if (__builtin_mul_overflow(numel, static_cast<uint64_t>(d), &numel)) {
        return Status::InvalidArgument("tensor blob: '" + record.name() + "' shape " + ShapeString(shape) +
                                       " overflows");
      }
    }
    uint64_t expected = 0;
    if (__builtin_mul_overflow(numel, static_cast<uint64_t>(c10::elementSize(dtype)), &expected)) {
      return Status::InvalidArgument("tensor blob: '" + record.name() + "' shape " + ShapeString(shape) + " overflows");
    }
    if (expected != record.data().size()) {
      return Status::InvalidArgument("tensor blob: '" + record.name() + "' " + record.dtype() + ShapeString(shape) +
                                     " needs " + std::to_string(expected) + " bytes, has " +
                                     std::to_string(record.data().size()));
    }
    torch::Tensor t = torch::empty(shape, torch::TensorOptions().dtype(dtype));
    if (expected > 0) std::memcpy(t.data_ptr(), record.data().data(), expected);
    out.emplace_back(record.name(), std::move(t));
  }
  if (meta != nullptr) {
    meta->clear();
    for (const auto& [key, value] : set.meta()) (*meta)[key] = value;
  }
  return out;
}

NamedTensors ModuleParameters(const torch::nn::Module& module, bool trainable_only) {
  NamedTensors out;
  for (const auto& item : module.named_parameters(/*recurse=*/true)) {
    if (trainable_only && !item.value().requires_grad()) continue;
    out.emplace_back(item.key(), item.value());
  }
  if (!trainable_only) {
    for (const auto& item : module.named_buffers(/*recurse=*/true)) {
      out.emplace_back(item.key(), item.value());
    }
  }
  return out;
}

Status LoadIntoModule(const NamedTensors& tensors, torch::nn::Module* module, bool require_all) {
  std::unordered_map<std::string, torch::Tensor> targets;
  for (const auto& item : module->named_parameters(true)) targets.emplace(item.key(), item.value());
  for (const auto& item : module->named_buffers(true)) targets.emplace(item.key(), item.value());
  // Check everything before copying anything: a bad blob leaves the module as it was.
  std::unordered_map<std::string, const torch::Tensor*> by_name;
  for (const auto& [name, tensor] : tensors) {
    auto it = targets.find(name);
    if (it == targets.end()) {
      return Status::InvalidArgument("LoadIntoModule: module has no parameter or buffer '" + name + "'");
    }
    const torch::Tensor& target = it->second;
    if (target.sizes() != tensor.sizes() || target.scalar_type() != tensor.scalar_type()) {
      return Status::InvalidArgument(
          "LoadIntoModule: '" + name + "' is " + std::string(c10::toString(tensor.scalar_type())) +
          ShapeString(tensor.sizes().vec()) + ", module has " + std::string(c10::toString(target.scalar_type())) +
          ShapeString(target.sizes().vec()));
    }
    by_name[name] = &tensor;
  }
  if (require_all) {
    for (const auto& item : module->named_parameters(true)) {
      if (by_name.count(item.key()) == 0) {
        return Status::InvalidArgument("LoadIntoModule: parameter '" + item.key() + "' missing from the tensors");
      }
    }
  }
  torch::NoGradGuard no_grad;
  for (const auto& [name, tensor] : by_name) targets.at(name).copy_(*tensor);
  return Status::Ok();
}

void WriteBlobFile(const std::string& path, const TensorBlob& blob) { WriteFileAtomic(path, blob.bytes); }

Result<NamedTensors> ReadBlobFile(const std::string& path, std::map<std::string, std::string>* meta) {
  Result<std::string> bytes = ReadFile(path);
  if (!bytes.ok()) return bytes.status();
  Result<NamedTensors> tensors = DecodeTensors(bytes->data(), bytes->size(), meta);
  if (!tensors.ok()) return Status::InvalidArgument(path + ": " + tensors.status().message());
  return tensors;
}

}  // namespace lift
