#include "lift/reward/torch_checkpoint.h"

#include <caffe2/serialize/inline_container.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <unordered_map>
#include <vector>

namespace lift::reward {
namespace {

struct Value;
using ValuePtr = std::shared_ptr<Value>;

// One unpickled Python value. Lists, tuples and dicts hold shared pointers
// because the pickle memo lets one object appear in several places.
struct Value {
  enum class Kind { kNone, kBool, kInt, kFloat, kString, kTuple, kList, kDict, kTensor, kStorage, kGlobal, kObject };
  Kind kind = Kind::kNone;
  int64_t i = 0;
  double f = 0;
  std::string s;                                    // string; global/object: "module.name"
  std::vector<ValuePtr> items;                      // tuple, list
  std::vector<std::pair<ValuePtr, ValuePtr>> dict;  // dict (insertion order)
  torch::Tensor tensor;                             // tensor; storage: flat 1-D tensor
};

ValuePtr Make(Value::Kind k) {
  auto v = std::make_shared<Value>();
  v->kind = k;
  return v;
}

class Unpickler {
 public:
  Unpickler(const std::string& path, caffe2::serialize::PyTorchStreamReader* reader, const char* data, size_t n)
      : path_(path), reader_(reader), begin_(data), p_(data), end_(data + n) {}

  ValuePtr Run() {
    while (true) {
      const uint8_t op = Byte();
      switch (op) {
        case 0x80: Byte(); break;                          // PROTO
        case 0x95: Take(8); break;                         // FRAME
        case '.': return Pop();                            // STOP
        case '(': marks_.push_back(stack_.size()); break;  // MARK
        case '}': Push(Make(Value::Kind::kDict)); break;
        case ']': Push(Make(Value::Kind::kList)); break;
        case ')': Push(Make(Value::Kind::kTuple)); break;
        case 0x8f: Push(Make(Value::Kind::kList)); break;  // EMPTY_SET (kept as a list)
        case 'N': Push(Make(Value::Kind::kNone)); break;
        case 0x88:
        case 0x89: {  // NEWTRUE, NEWFALSE
          auto v = Make(Value::Kind::kBool);
          v->i = op == 0x88;
          Push(v);
          break;
        }
        case 'K': PushInt(Byte()); break;                                              // BININT1
        case 'M': PushInt(static_cast<int64_t>(Le(2))); break;                         // BININT2
        case 'J': PushInt(static_cast<int32_t>(static_cast<uint32_t>(Le(4)))); break;  // BININT
        case 0x8a: PushLong(Byte()); break;                                            // LONG1
        case 0x8b: PushLong(static_cast<size_t>(Le(4))); break;                        // LONG4
        case 'G': {                                                                    // BINFLOAT (big endian)
          const char* b = Take(8);
          uint64_t bits = 0;
          for (int k = 0; k < 8; ++k) bits = (bits << 8) | static_cast<uint8_t>(b[k]);
          auto v = Make(Value::Kind::kFloat);
          std::memcpy(&v->f, &bits, 8);
          Push(v);
          break;
        }
        case 'X': PushString(static_cast<size_t>(Le(4))); break;   // BINUNICODE
        case 0x8c: PushString(Byte()); break;                      // SHORT_BINUNICODE
        case 0x8d: PushString(static_cast<size_t>(Le(8))); break;  // BINUNICODE8
        case 'T': PushString(static_cast<size_t>(Le(4))); break;   // BINSTRING
        case 'U': PushString(Byte()); break;                       // SHORT_BINSTRING
        case 'B': PushString(static_cast<size_t>(Le(4))); break;   // BINBYTES
        case 'C': PushString(Byte()); break;                       // SHORT_BINBYTES
        case 0x8e: PushString(static_cast<size_t>(Le(8))); break;  // BINBYTES8
        case 'q': memo_[Byte()] = Top(); break;                    // BINPUT
        case 'r': memo_[Le(4)] = Top(); break;                     // LONG_BINPUT
        case 0x94: memo_[memo_.size()] = Top(); break;             // MEMOIZE
        case 'h': Push(Memo(Byte())); break;                       // BINGET
        case 'j': Push(Memo(Le(4))); break;                        // LONG_BINGET
        case '0': Pop(); break;                                    // POP
        case '2': Push(Top()); break;                              // DUP
        case '1': PopMark(); break;                                // POP_MARK
        case 'c': {                                                // GLOBAL module\nname\n
          std::string module = Line();
          std::string name = Line();
          auto v = Make(Value::Kind::kGlobal);
          v->s = module + "." + name;
          Push(v);
          break;
        }
        case 0x93: {  // STACK_GLOBAL
          auto name = Pop();
          auto module = Pop();
          auto v = Make(Value::Kind::kGlobal);
          v->s = module->s + "." + name->s;
          Push(v);
          break;
        }
        case 't': {  // TUPLE
          auto v = Make(Value::Kind::kTuple);
          v->items = PopMark();
          Push(v);
          break;
        }
        case 0x85:
        case 0x86:
        case 0x87: {  // TUPLE1..3
          auto v = Make(Value::Kind::kTuple);
          const size_t n = op - 0x84;
          if (stack_.size() < n) Fail("stack underflow in TUPLE" + std::to_string(n));
          v->items.assign(stack_.end() - static_cast<std::ptrdiff_t>(n), stack_.end());
          stack_.resize(stack_.size() - n);
          Push(v);
          break;
        }
        case 'a': {  // APPEND
          auto item = Pop();
          Append(Top(), {item});
          break;
        }
        case 'e':
        case 0x90: {  // APPENDS, ADDITEMS
          auto items = PopMark();
          Append(Top(), items);
          break;
        }
        case 0x91: {  // FROZENSET
          auto v = Make(Value::Kind::kList);
          v->items = PopMark();
          Push(v);
          break;
        }
        case 's': {  // SETITEM
          auto value = Pop();
          auto key = Pop();
          SetItems(Top(), {key, value});
          break;
        }
        case 'u': {  // SETITEMS
          auto kv = PopMark();
          SetItems(Top(), kv);
          break;
        }
        case 'R': {  // REDUCE
          auto args = Pop();
          auto callable = Pop();
          Push(Reduce(callable, args));
          break;
        }
        case 0x81: {  // NEWOBJ cls args
          auto args = Pop();
          auto cls = Pop();
          Push(Reduce(cls, args));
          break;
        }
        case 0x92: {  // NEWOBJ_EX cls args kwargs
          Pop();
          auto args = Pop();
          auto cls = Pop();
          Push(Reduce(cls, args));
          break;
        }
        case 'b': {  // BUILD: state of an object
          auto state = Pop();
          auto obj = Top();
          if (obj->kind == Value::Kind::kDict && state->kind == Value::Kind::kDict) {
            for (auto& kv : state->dict) obj->dict.push_back(kv);
          }
          break;
        }
        case 'Q': {  // BINPERSID: a storage
          Push(LoadStorage(Pop()));
          break;
        }
        default: {
          char hex[8];
          std::snprintf(hex, sizeof(hex), "0x%02x", op);
          Fail(std::string("unsupported pickle opcode ") + hex);
        }
      }
    }
  }

 private:
  [[noreturn]] void Fail(const std::string& why) const {
    throw std::runtime_error("torch checkpoint '" + path_ + "': " + why + " (at byte " + std::to_string(pos()) +
                             " of data.pkl)");
  }
  size_t pos() const { return static_cast<size_t>(p_ - begin_); }
  const char* Take(size_t n) {
    if (static_cast<size_t>(end_ - p_) < n) Fail("truncated pickle");
    const char* b = p_;
    p_ += n;
    return b;
  }
  uint8_t Byte() { return static_cast<uint8_t>(*Take(1)); }
  uint64_t Le(int n) {
    const char* b = Take(static_cast<size_t>(n));
    uint64_t v = 0;
    for (int k = n - 1; k >= 0; --k) v = (v << 8) | static_cast<uint8_t>(b[k]);
    return v;
  }
  std::string Line() {
    const char* start = p_;
    while (p_ < end_ && *p_ != '\n') ++p_;
    if (p_ == end_) Fail("truncated GLOBAL");
    std::string s(start, p_);
    ++p_;
    return s;
  }
  void Push(ValuePtr v) { stack_.push_back(std::move(v)); }
  ValuePtr Pop() {
    if (stack_.empty() || (!marks_.empty() && stack_.size() <= marks_.back())) Fail("stack underflow");
    ValuePtr v = std::move(stack_.back());
    stack_.pop_back();
    return v;
  }
  ValuePtr Top() {
    if (stack_.empty()) Fail("stack underflow");
    return stack_.back();
  }
  std::vector<ValuePtr> PopMark() {
    if (marks_.empty()) Fail("no MARK");
    const size_t m = marks_.back();
    marks_.pop_back();
    std::vector<ValuePtr> items(stack_.begin() + static_cast<std::ptrdiff_t>(m), stack_.end());
    stack_.resize(m);
    return items;
  }
  ValuePtr Memo(uint64_t k) {
    auto it = memo_.find(k);
    if (it == memo_.end()) Fail("memo key " + std::to_string(k) + " never stored");
    return it->second;
  }
  void PushInt(int64_t x) {
    auto v = Make(Value::Kind::kInt);
    v->i = x;
    Push(v);
  }
  void PushLong(size_t n) {
    const char* b = Take(n);
    if (n > 8) Fail("integer wider than 64 bits");
    uint64_t u = 0;
    for (size_t k = n; k-- > 0;) u = (u << 8) | static_cast<uint8_t>(b[k]);
    if (n > 0 && n < 8 && (static_cast<uint8_t>(b[n - 1]) & 0x80)) u |= ~uint64_t{0} << (8 * n);  // sign
    PushInt(static_cast<int64_t>(u));
  }
  void PushString(size_t n) {
    auto v = Make(Value::Kind::kString);
    const char* b = Take(n);
    v->s.assign(b, n);
    Push(v);
  }
  void Append(const ValuePtr& target, const std::vector<ValuePtr>& items) {
    // Appends to an opaque object (a list subclass) are dropped with it.
    if (target->kind == Value::Kind::kList) target->items.insert(target->items.end(), items.begin(), items.end());
  }
  void SetItems(const ValuePtr& target, const std::vector<ValuePtr>& kv) {
    if (kv.size() % 2 != 0) Fail("odd number of SETITEMS values");
    if (target->kind != Value::Kind::kDict) return;  // a dict subclass we do not model
    for (size_t k = 0; k < kv.size(); k += 2) target->dict.emplace_back(kv[k], kv[k + 1]);
  }

  static std::vector<int64_t> Ints(const ValuePtr& tuple) {
    std::vector<int64_t> out;
    for (const auto& v : tuple->items) out.push_back(v->i);
    return out;
  }

  ValuePtr Reduce(const ValuePtr& callable, const ValuePtr& args) {
    const std::string name = callable->kind == Value::Kind::kGlobal ? callable->s : "";
    if (name == "collections.OrderedDict" || name == "builtins.dict") {
      auto d = Make(Value::Kind::kDict);
      // OrderedDict([(k, v), ...]) from older picklers.
      if (!args->items.empty() && args->items[0]->kind == Value::Kind::kList) {
        for (const auto& pair : args->items[0]->items) {
          if (pair->items.size() == 2) d->dict.emplace_back(pair->items[0], pair->items[1]);
        }
      }
      return d;
    }
    if (name == "torch._utils._rebuild_tensor_v2" || name == "torch._utils._rebuild_tensor") {
      // (storage, storage_offset, size, stride, ...)
      if (args->items.size() < 4 || args->items[0]->kind != Value::Kind::kStorage) {
        Fail(name + " without a storage");
      }
      auto t = Make(Value::Kind::kTensor);
      t->tensor = args->items[0]->tensor.as_strided(Ints(args->items[2]), Ints(args->items[3]), args->items[1]->i);
      return t;
    }
    if (name == "torch.jit._pickle.restore_type_tag") {
      // libtorch's pickle_save tags typed containers: (value, "Dict[str,Tensor]").
      if (args->items.empty()) Fail(name + " without a value");
      return args->items[0];
    }
    if (name == "torch._utils._rebuild_parameter" || name == "torch._utils._rebuild_parameter_with_state") {
      if (args->items.empty() || args->items[0]->kind != Value::Kind::kTensor) Fail(name + " without a tensor");
      return args->items[0];
    }
    // Any other class or function: an opaque object, never called.
    auto o = Make(Value::Kind::kObject);
    o->s = name.empty() ? "<call>" : name;
    return o;
  }

  static torch::ScalarType StorageDtype(const std::string& type) {
    static const std::map<std::string, torch::ScalarType> kTypes = {
        {"FloatStorage", torch::kFloat32},     {"DoubleStorage", torch::kFloat64}, {"HalfStorage", torch::kFloat16},
        {"BFloat16Storage", torch::kBFloat16}, {"LongStorage", torch::kInt64},     {"IntStorage", torch::kInt32},
        {"ShortStorage", torch::kInt16},       {"CharStorage", torch::kInt8},      {"ByteStorage", torch::kUInt8},
        {"BoolStorage", torch::kBool}};
    const auto dot = type.rfind('.');
    auto it = kTypes.find(dot == std::string::npos ? type : type.substr(dot + 1));
    if (it == kTypes.end()) throw std::invalid_argument(type);
    return it->second;
  }

  // ('storage', <class torch.XStorage>, key, location, numel)
  ValuePtr LoadStorage(const ValuePtr& pid) {
    if (pid->kind != Value::Kind::kTuple || pid->items.size() < 5 || pid->items[0]->s != "storage") {
      Fail("persistent id that is not a storage");
    }
    const std::string key = pid->items[2]->s;
    auto cached = storages_.find(key);
    if (cached != storages_.end()) return cached->second;
    torch::ScalarType dtype;
    try {
      dtype = StorageDtype(pid->items[1]->s);
    } catch (const std::invalid_argument&) {
      Fail("unsupported storage type " + pid->items[1]->s);
    }
    const int64_t numel = pid->items[4]->i;
    const std::string record = "data/" + key;
    if (!reader_->hasRecord(record)) Fail("storage record '" + record + "' is missing");
    auto [data, size] = reader_->getRecord(record);
    const size_t need = static_cast<size_t>(numel) * torch::elementSize(dtype);
    if (size < need) {
      Fail("storage record '" + record + "' has " + std::to_string(size) + " bytes, needs " + std::to_string(need));
    }
    auto v = Make(Value::Kind::kStorage);
    v->tensor = torch::empty({numel}, torch::TensorOptions().dtype(dtype));
    if (need > 0) std::memcpy(v->tensor.data_ptr(), data.get(), need);
    storages_[key] = v;
    return v;
  }

  std::string path_;
  caffe2::serialize::PyTorchStreamReader* reader_;
  const char* begin_;
  const char* p_;
  const char* end_;
  std::vector<ValuePtr> stack_;
  std::vector<size_t> marks_;
  std::unordered_map<uint64_t, ValuePtr> memo_;
  std::map<std::string, ValuePtr> storages_;
};

std::string KindName(const Value& v) {
  switch (v.kind) {
    case Value::Kind::kNone: return "None";
    case Value::Kind::kBool: return "bool";
    case Value::Kind::kInt: return "int";
    case Value::Kind::kFloat: return "float";
    case Value::Kind::kString: return "str";
    case Value::Kind::kTuple: return "tuple";
    case Value::Kind::kList: return "list";
    case Value::Kind::kDict: return "dict";
    case Value::Kind::kTensor: return "tensor";
    case Value::Kind::kStorage: return "storage";
    case Value::Kind::kGlobal: return "class " + v.s;
    case Value::Kind::kObject: return "object of " + v.s;
  }
  return "?";
}

}  // namespace

std::map<std::string, torch::Tensor> ReadTorchStateDict(const std::string& path) {
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw std::runtime_error("torch checkpoint '" + path + "': cannot open");
    char magic[2] = {0, 0};
    probe.read(magic, 2);
    if (magic[0] != 'P' || magic[1] != 'K') {
      throw std::runtime_error("torch checkpoint '" + path +
                               "': not a zip archive (a torch.save file from PyTorch < 1.6, or not a "
                               "checkpoint); re-save it with torch.save on PyTorch >= 1.6");
    }
  }
  std::unique_ptr<caffe2::serialize::PyTorchStreamReader> reader;
  at::DataPtr pkl;
  size_t pkl_size = 0;
  try {
    reader = std::make_unique<caffe2::serialize::PyTorchStreamReader>(path);
    std::tie(pkl, pkl_size) = reader->getRecord("data.pkl");
  } catch (const c10::Error& e) {
    throw std::runtime_error("torch checkpoint '" + path +
                             "': not a readable torch.save archive: " + e.what_without_backtrace());
  }
  Unpickler unpickler(path, reader.get(), static_cast<const char*>(pkl.get()), pkl_size);
  ValuePtr top = unpickler.Run();
  if (top->kind != Value::Kind::kDict) {
    throw std::runtime_error("torch checkpoint '" + path + "': holds a " + KindName(*top) + ", not a dict");
  }
  ValuePtr state = top;
  for (const auto& [k, v] : top->dict) {
    if (k->kind == Value::Kind::kString && k->s == "state_dict" && v->kind == Value::Kind::kDict) state = v;
  }
  std::map<std::string, torch::Tensor> out;
  for (const auto& [k, v] : state->dict) {
    if (k->kind != Value::Kind::kString) {
      throw std::runtime_error("torch checkpoint '" + path + "': a state-dict key is a " + KindName(*k));
    }
    if (v->kind != Value::Kind::kTensor) {
      throw std::runtime_error("torch checkpoint '" + path + "': state-dict entry '" + k->s + "' is a " + KindName(*v) +
                               ", not a tensor");
    }
    out[k->s] = v->tensor;
  }
  if (out.empty()) throw std::runtime_error("torch checkpoint '" + path + "': no tensors in its state dict");
  return out;
}

}  // namespace lift::reward
