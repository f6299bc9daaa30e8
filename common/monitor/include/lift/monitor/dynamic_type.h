// Decoding DDS samples with no compiled-in types: a DynamicType is built
// from the XTypes COMPLETE TypeObjects that type discovery (TypeLookup)
// delivers, and decodes serialized samples (XCDR1 or XCDR2, either byte
// order) into one line of text.
//
//   dds_topic_descriptor_t* desc;  // from dds_create_topic_descriptor
//   auto type = DynamicType::Resolve(participant, type_info, timeout);
//   std::string text = type->Format(bytes, size, FormatOptions{});
//
// Supported: structs (final, appendable; inheritance; optional members in
// XCDR2), primitives, strings, enums, aliases, sequences and arrays of any of
// these. Unions, maps, bitsets and mutable structs are shown as "<kind,
// N bytes>" and skipped using their delimiter header (XCDR2) — or end the
// decode with a note when they have none. Long primitive sequences are shown
// by element count, byte size and lift::Hash64 of their bytes.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "lift/common/status.h"

namespace lift::monitor {

struct FormatOptions {
  // Primitive sequences/arrays longer than this print as
  // "<N x float32, B bytes, hash H>"; shorter ones print every element.
  size_t max_elements = 16;
};

class DynamicType {
 public:
  enum class Kind { kPrimitive, kString, kEnum, kSequence, kArray, kStruct, kUnsupported };

  // Builds the type tree of `type_info` (the COMPLETE type id), asking the
  // participant's type library for each nested type (TypeLookup requests go
  // out to the writers when the types are not known locally yet).
  static Result<std::shared_ptr<const DynamicType>> Resolve(dds_entity_t participant, const dds_typeinfo_t* type_info,
                                                            dds_duration_t timeout);

  // Decodes one serialized sample (4-byte encapsulation header + payload).
  // A malformed or truncated sample gives the fields decoded so far and an
  // "<error: ...>" note, never a crash.
  std::string Format(const uint8_t* data, size_t size, const FormatOptions& options) const;

  const std::string& name() const { return name_; }
  Kind kind() const { return kind_; }

  // Tree nodes; public so the resolver can build them.
  struct Member {
    std::string name;
    bool optional = false;
    bool key = false;
    std::shared_ptr<const DynamicType> type;
  };
  Kind kind_ = Kind::kUnsupported;
  std::string name_;                                      // type name, or "float32", "string<64>", ...
  uint8_t primitive = 0;                                  // DDS_XTypes_TK_* for primitives
  uint32_t bound = 0;                                     // strings / sequences; 0 = unbounded
  std::vector<uint32_t> dims;                             // arrays
  std::shared_ptr<const DynamicType> element;             // sequences / arrays
  std::vector<Member> members;                            // structs (base type members first)
  uint16_t extensibility = 0;                             // DDS_XTypes_IS_FINAL / _APPENDABLE / _MUTABLE
  uint32_t enum_bits = 32;                                // enums
  std::vector<std::pair<int32_t, std::string>> literals;  // enums
};

// Byte size of a primitive (DDS_XTypes_TK_*), 0 when not primitive.
size_t PrimitiveSize(uint8_t tk);

}  // namespace lift::monitor
