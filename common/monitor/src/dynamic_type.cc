#include "lift/monitor/dynamic_type.h"

// ddsi_typelib.h uses the QoS types without including them: ddsi_xqos.h first.
#include <dds/ddsi/ddsi_xqos.h>

#include <dds/ddsi/ddsi_typelib.h>
#include <dds/ddsi/ddsi_xt_impl.h>
#include <dds/ddsi/ddsi_xt_typeinfo.h>

#include <cinttypes>
#include <cstring>
#include <map>
#include <sstream>
#include <stdexcept>

#include "lift/common/hash.h"

namespace lift::monitor {

namespace {

// DDS_XTypes_TK_INT8 / TK_UINT8 (XTypes 1.3) are not in every 0.10 header.
constexpr uint8_t kTkInt8 = 0x0C;
constexpr uint8_t kTkUint8 = 0x0D;

const char* PrimitiveName(uint8_t tk) {
  switch (tk) {
    case DDS_XTypes_TK_BOOLEAN: return "boolean";
    case DDS_XTypes_TK_BYTE: return "octet";
    case kTkInt8: return "int8";
    case kTkUint8: return "uint8";
    case DDS_XTypes_TK_INT16: return "int16";
    case DDS_XTypes_TK_UINT16: return "uint16";
    case DDS_XTypes_TK_INT32: return "int32";
    case DDS_XTypes_TK_UINT32: return "uint32";
    case DDS_XTypes_TK_INT64: return "int64";
    case DDS_XTypes_TK_UINT64: return "uint64";
    case DDS_XTypes_TK_FLOAT32: return "float32";
    case DDS_XTypes_TK_FLOAT64: return "float64";
    case DDS_XTypes_TK_FLOAT128: return "float128";
    case DDS_XTypes_TK_CHAR8: return "char8";
    case DDS_XTypes_TK_CHAR16: return "char16";
    default: return "?";
  }
}

using TypePtr = std::shared_ptr<const DynamicType>;

class Resolver {
 public:
  Resolver(dds_entity_t participant, dds_duration_t timeout) : participant_(participant), timeout_(timeout) {}

  TypePtr FromIdentifier(const DDS_XTypes_TypeIdentifier& id, int depth) {
    if (depth > 32) throw std::runtime_error("type nesting deeper than 32 (recursive type?)");
    auto t = std::make_shared<DynamicType>();
    switch (id._d) {
      case DDS_XTypes_TI_STRING8_SMALL:
      case DDS_XTypes_TI_STRING8_LARGE:
        t->kind_ = DynamicType::Kind::kString;
        t->bound = id._d == DDS_XTypes_TI_STRING8_SMALL ? id._u.string_sdefn.bound : id._u.string_ldefn.bound;
        t->name_ = t->bound ? "string<" + std::to_string(t->bound) + ">" : "string";
        return t;
      case DDS_XTypes_TI_PLAIN_SEQUENCE_SMALL:
      case DDS_XTypes_TI_PLAIN_SEQUENCE_LARGE: {
        const bool small = id._d == DDS_XTypes_TI_PLAIN_SEQUENCE_SMALL;
        t->kind_ = DynamicType::Kind::kSequence;
        t->bound = small ? id._u.seq_sdefn.bound : id._u.seq_ldefn.bound;
        t->element = FromIdentifier(small ? *id._u.seq_sdefn.element_identifier : *id._u.seq_ldefn.element_identifier,
                                    depth + 1);
        t->name_ = "sequence<" + t->element->name() + (t->bound ? "," + std::to_string(t->bound) : std::string()) + ">";
        return t;
      }
      case DDS_XTypes_TI_PLAIN_ARRAY_SMALL:
      case DDS_XTypes_TI_PLAIN_ARRAY_LARGE: {
        const bool small = id._d == DDS_XTypes_TI_PLAIN_ARRAY_SMALL;
        t->kind_ = DynamicType::Kind::kArray;
        if (small) {
          for (uint32_t i = 0; i < id._u.array_sdefn.array_bound_seq._length; ++i)
            t->dims.push_back(id._u.array_sdefn.array_bound_seq._buffer[i]);
        } else {
          for (uint32_t i = 0; i < id._u.array_ldefn.array_bound_seq._length; ++i)
            t->dims.push_back(id._u.array_ldefn.array_bound_seq._buffer[i]);
        }
        t->element = FromIdentifier(
            small ? *id._u.array_sdefn.element_identifier : *id._u.array_ldefn.element_identifier, depth + 1);
        t->name_ = t->element->name();
        for (uint32_t d : t->dims) t->name_ += "[" + std::to_string(d) + "]";
        return t;
      }
      case DDS_XTypes_EK_COMPLETE: return FromHash(id, depth);
      case DDS_XTypes_EK_MINIMAL: throw std::runtime_error("only a MINIMAL type id is available (no member names)");
      default:
        if (PrimitiveSize(id._d) > 0) {
          t->kind_ = DynamicType::Kind::kPrimitive;
          t->primitive = id._d;
          t->name_ = PrimitiveName(id._d);
          return t;
        }
        t->kind_ = DynamicType::Kind::kUnsupported;
        t->name_ = "<type id kind " + std::to_string(id._d) + ">";
        return t;
    }
  }

 private:
  TypePtr FromHash(const DDS_XTypes_TypeIdentifier& id, int depth) {
    const std::string key(reinterpret_cast<const char*>(id._u.equivalence_hash), sizeof(id._u.equivalence_hash));
    if (auto it = cache_.find(key); it != cache_.end()) return it->second;
    dds_typeobj_t* obj = nullptr;
    const dds_return_t rc = dds_get_typeobj(participant_, reinterpret_cast<const dds_typeid_t*>(&id), timeout_, &obj);
    if (rc != DDS_RETCODE_OK || obj == nullptr) {
      throw std::runtime_error(std::string("dds_get_typeobj: ") + dds_strretcode(rc));
    }
    TypePtr t;
    try {
      t = FromObject(obj->x, depth);
    } catch (...) {
      dds_free_typeobj(obj);
      throw;
    }
    dds_free_typeobj(obj);
    cache_[key] = t;
    return t;
  }

  TypePtr FromObject(const DDS_XTypes_TypeObject& obj, int depth) {
    if (obj._d != DDS_XTypes_EK_COMPLETE) throw std::runtime_error("not a COMPLETE type object");
    const DDS_XTypes_CompleteTypeObject& c = obj._u.complete;
    auto t = std::make_shared<DynamicType>();
    switch (c._d) {
      case DDS_XTypes_TK_STRUCTURE: {
        const DDS_XTypes_CompleteStructType& s = c._u.struct_type;
        t->kind_ = DynamicType::Kind::kStruct;
        t->name_ = s.header.detail.type_name;
        t->extensibility = s.struct_flags & (DDS_XTypes_IS_FINAL | DDS_XTypes_IS_APPENDABLE | DDS_XTypes_IS_MUTABLE);
        if (s.header.base_type._d != DDS_XTypes_TK_NONE) {
          TypePtr base = FromIdentifier(s.header.base_type, depth + 1);
          if (base->kind() == DynamicType::Kind::kStruct) t->members = base->members;
        }
        for (uint32_t i = 0; i < s.member_seq._length; ++i) {
          const DDS_XTypes_CompleteStructMember& m = s.member_seq._buffer[i];
          DynamicType::Member member;
          member.name = m.detail.name;
          member.optional = (m.common.member_flags & DDS_XTypes_IS_OPTIONAL) != 0;
          member.key = (m.common.member_flags & DDS_XTypes_IS_KEY) != 0;
          member.type = FromIdentifier(m.common.member_type_id, depth + 1);
          t->members.push_back(std::move(member));
        }
        return t;
      }
      case DDS_XTypes_TK_ALIAS: return FromIdentifier(c._u.alias_type.body.common.related_type, depth + 1);
      case DDS_XTypes_TK_ENUM: {
        const DDS_XTypes_CompleteEnumeratedType& e = c._u.enumerated_type;
        t->kind_ = DynamicType::Kind::kEnum;
        t->name_ = e.header.detail.type_name;
        t->enum_bits = e.header.common.bit_bound;
        for (uint32_t i = 0; i < e.literal_seq._length; ++i) {
          t->literals.emplace_back(e.literal_seq._buffer[i].common.value, e.literal_seq._buffer[i].detail.name);
        }
        return t;
      }
      case DDS_XTypes_TK_SEQUENCE: {
        const DDS_XTypes_CompleteSequenceType& s = c._u.sequence_type;
        t->kind_ = DynamicType::Kind::kSequence;
        t->bound = s.header.common.bound;
        t->element = FromIdentifier(s.element.common.type, depth + 1);
        t->name_ = "sequence<" + t->element->name() + ">";
        return t;
      }
      case DDS_XTypes_TK_ARRAY: {
        const DDS_XTypes_CompleteArrayType& a = c._u.array_type;
        t->kind_ = DynamicType::Kind::kArray;
        for (uint32_t i = 0; i < a.header.common.bound_seq._length; ++i)
          t->dims.push_back(a.header.common.bound_seq._buffer[i]);
        t->element = FromIdentifier(a.element.common.type, depth + 1);
        t->name_ = t->element->name();
        for (uint32_t d : t->dims) t->name_ += "[" + std::to_string(d) + "]";
        return t;
      }
      default:
        t->kind_ = DynamicType::Kind::kUnsupported;
        t->name_ = c._d == DDS_XTypes_TK_UNION     ? "union"
                   : c._d == DDS_XTypes_TK_MAP     ? "map"
                   : c._d == DDS_XTypes_TK_BITSET  ? "bitset"
                   : c._d == DDS_XTypes_TK_BITMASK ? "bitmask"
                                                   : "type kind " + std::to_string(c._d);
        return t;
    }
  }

  dds_entity_t participant_;
  dds_duration_t timeout_;
  std::map<std::string, TypePtr> cache_;
};

// A bounds-checked reader over one serialized sample.
class Cursor {
 public:
  Cursor(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  bool xcdr2 = false;
  bool little = true;

  void Align(size_t n) {
    if (xcdr2 && n > 4) n = 4;
    const size_t rel = pos_ - base_;
    if (rel % n) pos_ += n - rel % n;
    if (pos_ > size_) throw std::out_of_range("truncated sample");
  }
  const uint8_t* Take(size_t n) {
    if (n > size_ - pos_) throw std::out_of_range("truncated sample");
    const uint8_t* p = data_ + pos_;
    pos_ += n;
    return p;
  }
  uint64_t Unsigned(size_t n) {
    Align(n);
    const uint8_t* p = Take(n);
    uint64_t v = 0;
    for (size_t i = 0; i < n; ++i) v |= uint64_t{p[little ? i : n - 1 - i]} << (8 * i);
    return v;
  }
  uint32_t U32() { return static_cast<uint32_t>(Unsigned(4)); }
  void SetBase() { base_ = pos_; }
  size_t pos() const { return pos_; }
  size_t size() const { return size_; }
  void Seek(size_t pos) {
    if (pos > size_) throw std::out_of_range("delimiter beyond end of sample");
    pos_ = pos;
  }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  size_t base_ = 0;
};

bool IsPrimitiveLike(const DynamicType& t) {
  return t.kind() == DynamicType::Kind::kPrimitive || t.kind() == DynamicType::Kind::kEnum;
}

size_t EnumSize(const DynamicType& t) { return t.enum_bits <= 8 ? 1 : t.enum_bits <= 16 ? 2 : 4; }

class Formatter {
 public:
  Formatter(Cursor* cursor, const FormatOptions& options, std::ostringstream* out)
      : c_(*cursor), options_(options), out_(*out) {}

  void Value(const DynamicType& t) {
    switch (t.kind()) {
      case DynamicType::Kind::kPrimitive: Primitive(t.primitive); return;
      case DynamicType::Kind::kEnum: Enum(t); return;
      case DynamicType::Kind::kString: String(); return;
      case DynamicType::Kind::kSequence: {
        size_t end = 0;
        const bool delimited = c_.xcdr2 && !IsPrimitiveLike(*t.element);
        if (delimited) end = Delimiter();
        const uint32_t n = c_.U32();
        Elements(*t.element, n);
        if (delimited) c_.Seek(end);
        return;
      }
      case DynamicType::Kind::kArray: {
        size_t n = 1;
        for (uint32_t d : t.dims) n *= d;
        size_t end = 0;
        const bool delimited = c_.xcdr2 && !IsPrimitiveLike(*t.element);
        if (delimited) end = Delimiter();
        Elements(*t.element, n);
        if (delimited) c_.Seek(end);
        return;
      }
      case DynamicType::Kind::kStruct: Struct(t); return;
      case DynamicType::Kind::kUnsupported:
        if (!c_.xcdr2) throw std::runtime_error("cannot skip a " + t.name() + " in XCDR1");
        {
          const size_t end = Delimiter();
          out_ << "<" << t.name() << ", " << end - c_.pos() << " bytes>";
          c_.Seek(end);
        }
        return;
    }
  }

 private:
  // Reads an XCDR2 DHEADER; returns the end offset of the delimited object.
  size_t Delimiter() {
    const uint32_t size = c_.U32();
    if (size > c_.size() - c_.pos()) throw std::out_of_range("delimiter beyond end of sample");
    return c_.pos() + size;
  }

  void Struct(const DynamicType& t) {
    if (t.extensibility & DDS_XTypes_IS_MUTABLE) {
      if (!c_.xcdr2) throw std::runtime_error("mutable struct in XCDR1 is not decoded");
      const size_t end = Delimiter();
      out_ << "<mutable " << t.name() << ", " << end - c_.pos() << " bytes>";
      c_.Seek(end);
      return;
    }
    const bool delimited = c_.xcdr2 && (t.extensibility & DDS_XTypes_IS_APPENDABLE);
    const size_t end = delimited ? Delimiter() : 0;
    out_ << "{";
    bool first = true;
    for (const DynamicType::Member& m : t.members) {
      // An appendable sample from an older writer may stop early.
      if (delimited && c_.pos() >= end) break;
      out_ << (first ? "" : ", ") << m.name << ": ";
      first = false;
      if (m.optional) {
        if (!c_.xcdr2) throw std::runtime_error("optional member in XCDR1 is not decoded");
        if (*c_.Take(1) == 0) {
          out_ << "(absent)";
          continue;
        }
      }
      Value(*m.type);
    }
    out_ << "}";
    if (delimited) c_.Seek(end);
  }

  void Elements(const DynamicType& element, size_t n) {
    if (IsPrimitiveLike(element) && n > options_.max_elements) {
      const size_t width =
          element.kind() == DynamicType::Kind::kEnum ? EnumSize(element) : PrimitiveSize(element.primitive);
      c_.Align(width);
      if (n > (c_.size() - c_.pos()) / width) throw std::out_of_range("truncated sequence");
      const uint8_t* p = c_.Take(n * width);
      out_ << "<" << n << " x " << element.name() << ", " << n * width << " bytes, hash "
           << HashHex(Hash64(p, n * width)) << ">";
      return;
    }
    out_ << "[";
    for (size_t i = 0; i < n; ++i) {
      if (i) out_ << ", ";
      if (i >= options_.max_elements && !IsPrimitiveLike(element)) {
        // Still decode to stay in sync, but do not print.
        std::ostringstream sink;
        Formatter quiet(&c_, options_, &sink);
        for (; i < n; ++i) quiet.Value(element);
        out_ << "... (" << n << " elements)";
        break;
      }
      Value(element);
    }
    out_ << "]";
  }

  void String() {
    const uint32_t n = c_.U32();
    const uint8_t* p = c_.Take(n);
    std::string s(reinterpret_cast<const char*>(p), n > 0 ? n - 1 : 0);
    out_ << '"';
    for (char ch : s) {
      if (ch == '"' || ch == '\\')
        out_ << '\\' << ch;
      else if (ch == '\n')
        out_ << "\\n";
      else if (static_cast<unsigned char>(ch) < 0x20)
        out_ << "\\x" << std::hex << int(ch) << std::dec;
      else
        out_ << ch;
    }
    out_ << '"';
  }

  void Enum(const DynamicType& t) {
    const size_t n = EnumSize(t);
    const int32_t v = static_cast<int32_t>(c_.Unsigned(n));
    for (const auto& [value, name] : t.literals) {
      if (value == v) {
        out_ << name;
        return;
      }
    }
    out_ << v;
  }

  void Primitive(uint8_t tk) {
    const size_t n = PrimitiveSize(tk);
    const uint64_t raw = c_.Unsigned(n);
    switch (tk) {
      case DDS_XTypes_TK_BOOLEAN: out_ << (raw ? "true" : "false"); break;
      case DDS_XTypes_TK_CHAR8: out_ << "'" << static_cast<char>(raw) << "'"; break;
      case DDS_XTypes_TK_BYTE:
      case kTkUint8:
      case DDS_XTypes_TK_UINT16:
      case DDS_XTypes_TK_UINT32:
      case DDS_XTypes_TK_UINT64:
      case DDS_XTypes_TK_CHAR16: out_ << raw; break;
      case kTkInt8: out_ << int{static_cast<int8_t>(raw)}; break;
      case DDS_XTypes_TK_INT16: out_ << static_cast<int16_t>(raw); break;
      case DDS_XTypes_TK_INT32: out_ << static_cast<int32_t>(raw); break;
      case DDS_XTypes_TK_INT64: out_ << static_cast<int64_t>(raw); break;
      case DDS_XTypes_TK_FLOAT32: {
        const uint32_t bits = static_cast<uint32_t>(raw);
        float f;
        std::memcpy(&f, &bits, 4);
        out_ << f;
        break;
      }
      case DDS_XTypes_TK_FLOAT64: {
        double d;
        std::memcpy(&d, &raw, 8);
        out_ << d;
        break;
      }
      default: out_ << "<" << PrimitiveName(tk) << ">"; break;
    }
  }

  Cursor& c_;
  const FormatOptions& options_;
  std::ostringstream& out_;
};

}  // namespace

size_t PrimitiveSize(uint8_t tk) {
  switch (tk) {
    case DDS_XTypes_TK_BOOLEAN:
    case DDS_XTypes_TK_BYTE:
    case kTkInt8:
    case kTkUint8:
    case DDS_XTypes_TK_CHAR8: return 1;
    case DDS_XTypes_TK_INT16:
    case DDS_XTypes_TK_UINT16:
    case DDS_XTypes_TK_CHAR16: return 2;
    case DDS_XTypes_TK_INT32:
    case DDS_XTypes_TK_UINT32:
    case DDS_XTypes_TK_FLOAT32: return 4;
    case DDS_XTypes_TK_INT64:
    case DDS_XTypes_TK_UINT64:
    case DDS_XTypes_TK_FLOAT64: return 8;
    default: return 0;  // FLOAT128 is not decoded (no portable type)
  }
}

Result<std::shared_ptr<const DynamicType>> DynamicType::Resolve(dds_entity_t participant,
                                                                const dds_typeinfo_t* type_info,
                                                                dds_duration_t timeout) {
  if (type_info == nullptr) return Status::NotFound("writer published no type information");
  const ddsi_typeid_t* id = ddsi_typeinfo_complete_typeid(type_info);
  if (id == nullptr) return Status::NotFound("no COMPLETE type id in the type information");
  try {
    Resolver resolver(participant, timeout);
    return resolver.FromIdentifier(id->x, 0);
  } catch (const std::exception& e) {
    return Status::Unavailable(std::string("resolving type: ") + e.what());
  }
}

std::string DynamicType::Format(const uint8_t* data, size_t size, const FormatOptions& options) const {
  std::ostringstream out;
  try {
    if (size < 4) throw std::out_of_range("no encapsulation header");
    const uint16_t encoding = static_cast<uint16_t>((data[0] << 8) | data[1]);
    Cursor cursor(data, size);
    cursor.Take(4);
    cursor.SetBase();
    switch (encoding) {
      case 0x0000:
      case 0x0001: cursor.xcdr2 = false; break;  // CDR_BE / CDR_LE
      case 0x0006:
      case 0x0007:  // CDR2
      case 0x0008:
      case 0x0009:  // D_CDR2
      case 0x000a:
      case 0x000b: cursor.xcdr2 = true; break;  // PL_CDR2
      default: throw std::runtime_error("unsupported encapsulation 0x" + HashHex(encoding).substr(12));
    }
    cursor.little = (encoding & 1) != 0;
    Formatter formatter(&cursor, options, &out);
    formatter.Value(*this);
  } catch (const std::exception& e) {
    out << " <error: " << e.what() << ">";
  }
  return out.str();
}

}  // namespace lift::monitor
