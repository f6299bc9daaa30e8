#include "lift/common/config.h"

#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include "lift/common/hash.h"
#include "lift/common/strings.h"

namespace lift {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;
using google::protobuf::TextFormat;

// Collects the first parser error with its line.
class FirstErrorCollector : public google::protobuf::io::ErrorCollector {
 public:
  explicit FirstErrorCollector(std::string name) : name_(std::move(name)) {}
  void AddError(int line, int column, const std::string& message) override {
    if (!has_error_) {
      has_error_ = true;
      where_ = name_ + ":" + std::to_string(line + 1);
      reason_ = message + " (column " + std::to_string(column + 1) + ")";
    }
  }
  void AddWarning(int, int, const std::string&) override {}
  bool has_error() const { return has_error_; }
  const std::string& where() const { return where_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string name_;
  bool has_error_ = false;
  std::string where_;
  std::string reason_;
};

void CollectLines(const Message& message, const TextFormat::ParseInfoTree& tree, const std::string& prefix,
                  std::map<std::string, int>* lines) {
  const Reflection* reflection = message.GetReflection();
  std::vector<const FieldDescriptor*> fields;
  reflection->ListFields(message, &fields);
  for (const FieldDescriptor* field : fields) {
    const std::string path = prefix.empty() ? field->name() : prefix + "." + field->name();
    const int count = field->is_repeated() ? reflection->FieldSize(message, field) : 1;
    for (int i = 0; i < count; ++i) {
      const auto location = tree.GetLocation(field, field->is_repeated() ? i : -1);
      if (location.line >= 0 && lines->count(path) == 0) (*lines)[path] = location.line + 1;
      if (field->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
        const Message& child = field->is_repeated() ? reflection->GetRepeatedMessage(message, field, i)
                                                    : reflection->GetMessage(message, field);
        const TextFormat::ParseInfoTree* subtree = tree.GetTreeForNested(field, field->is_repeated() ? i : -1);
        if (subtree != nullptr) CollectLines(child, *subtree, path, lines);
      }
    }
  }
}

}  // namespace

std::string ConfigSource::Where(const std::string& field_path) const {
  if (auto it = overrides_.find(field_path); it != overrides_.end()) return it->second;
  if (auto it = lines_.find(field_path); it != lines_.end()) {
    return file_ + ":" + std::to_string(it->second);
  }
  return field_path + " (default)";
}

namespace {

// The field a dotted path ("a.b.c") names and the message holding it,
// descending through singular message fields (created on the way); nullopt
// with *error saying why otherwise.
struct FieldAt {
  Message* message;
  const FieldDescriptor* field;
};
std::optional<FieldAt> ResolveFieldPath(Message* message, const std::string& path, std::string* error) {
  std::stringstream parts(path);
  std::string part;
  std::vector<std::string> names;
  while (std::getline(parts, part, '.')) names.push_back(part);
  Message* target = message;
  for (size_t i = 0; i < names.size(); ++i) {
    const Descriptor* descriptor = target->GetDescriptor();
    const FieldDescriptor* field = descriptor->FindFieldByName(names[i]);
    if (field == nullptr) {
      *error = "no field '" + names[i] + "' in " + descriptor->full_name();
      return std::nullopt;
    }
    if (i + 1 == names.size()) return FieldAt{target, field};
    if (field->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE || field->is_repeated()) {
      *error = "'" + names[i] + "' is not a nested message";
      return std::nullopt;
    }
    target = target->GetReflection()->MutableMessage(target, field);
  }
  *error = "empty field path";
  return std::nullopt;
}

}  // namespace

void ApplyOverride(const std::string& override_text, Message* message) {
  const std::string where = "--set " + override_text;
  const auto eq = override_text.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError(where, "expected path.to.field=value");
  }
  const std::string path = TrimSpace(override_text.substr(0, eq));
  std::string value = TrimSpace(override_text.substr(eq + 1));
  std::string error;
  const std::optional<FieldAt> at = ResolveFieldPath(message, path, &error);
  if (!at) throw ConfigError(where, error);
  Message* target = at->message;
  const FieldDescriptor* field = at->field;
  const Reflection* reflection = target->GetReflection();
  if (field->cpp_type() == FieldDescriptor::CPPTYPE_STRING && !value.empty() && value.front() != '"' &&
      value.front() != '\'') {
    // Bare strings are convenient on a command line: quote them.
    std::string quoted = "\"";
    for (char c : value) {
      if (c == '"' || c == '\\') quoted += '\\';
      quoted += c;
    }
    value = quoted + "\"";
  }
  if (field->is_repeated()) {
    // "a=x" appends one element; "a=" clears the list.
    if (value.empty()) {
      reflection->ClearField(target, field);
      return;
    }
    const std::string text = field->name() + ": " + value;
    std::unique_ptr<Message> scratch(target->New());
    TextFormat::Parser parser;
    FirstErrorCollector errors(where);
    parser.RecordErrorsTo(&errors);
    if (!parser.ParseFromString(text, scratch.get())) {
      throw ConfigError(where, "bad value '" + value + "' for " + field->full_name() +
                                   (errors.has_error() ? ": " + errors.reason() : ""));
    }
    target->MergeFrom(*scratch);
    return;
  }
  // A Parser with a collector: the reason goes into the error, not to
  // protobuf's own stderr logging.
  TextFormat::Parser parser;
  FirstErrorCollector errors(where);
  parser.RecordErrorsTo(&errors);
  if (!parser.ParseFieldValueFromString(value, field, target)) {
    throw ConfigError(where, "bad value '" + value + "' for " + field->full_name() + " (" + field->type_name() + ")");
  }
}

ConfigSource ParseTextConfig(const std::string& name, const std::string& text,
                             const std::vector<std::string>& overrides, Message* message) {
  ConfigSource source;
  source.file_ = name;
  message->Clear();
  if (!text.empty()) {
    TextFormat::Parser parser;
    FirstErrorCollector errors(name);
    TextFormat::ParseInfoTree tree;
    parser.RecordErrorsTo(&errors);
    parser.WriteLocationsTo(&tree);
    if (!parser.ParseFromString(text, message)) {
      if (errors.has_error()) throw ConfigError(errors.where(), errors.reason());
      throw ConfigError(name, "could not parse text-format config");
    }
    CollectLines(*message, tree, "", &source.lines_);
  }
  for (const std::string& override_text : overrides) {
    ApplyOverride(override_text, message);
    const auto eq = override_text.find('=');
    source.overrides_[TrimSpace(override_text.substr(0, eq))] = "--set " + override_text;
  }
  return source;
}

ConfigSource LoadTextConfig(const std::string& path, const std::vector<std::string>& overrides, Message* message) {
  std::string text;
  if (!path.empty()) {
    std::ifstream in(path);
    if (!in) throw ConfigError(path, "cannot open config file");
    std::stringstream buffer;
    buffer << in.rdbuf();
    text = buffer.str();
    if (text.empty()) text = "\n";  // an empty file is valid: all defaults
  }
  return ParseTextConfig(path.empty() ? "<defaults>" : path, text, overrides, message);
}

void MaterializeDefaults(Message* message) {
  const Descriptor* descriptor = message->GetDescriptor();
  const Reflection* reflection = message->GetReflection();
  for (int i = 0; i < descriptor->field_count(); ++i) {
    const FieldDescriptor* f = descriptor->field(i);
    if (f->is_repeated()) continue;
    if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      MaterializeDefaults(reflection->MutableMessage(message, f));
      continue;
    }
    if (reflection->HasField(*message, f) || f->containing_oneof() != nullptr) continue;
    switch (f->cpp_type()) {
      case FieldDescriptor::CPPTYPE_INT32: reflection->SetInt32(message, f, reflection->GetInt32(*message, f)); break;
      case FieldDescriptor::CPPTYPE_INT64: reflection->SetInt64(message, f, reflection->GetInt64(*message, f)); break;
      case FieldDescriptor::CPPTYPE_UINT32:
        reflection->SetUInt32(message, f, reflection->GetUInt32(*message, f));
        break;
      case FieldDescriptor::CPPTYPE_UINT64:
        reflection->SetUInt64(message, f, reflection->GetUInt64(*message, f));
        break;
      case FieldDescriptor::CPPTYPE_DOUBLE:
        reflection->SetDouble(message, f, reflection->GetDouble(*message, f));
        break;
      case FieldDescriptor::CPPTYPE_FLOAT: reflection->SetFloat(message, f, reflection->GetFloat(*message, f)); break;
      case FieldDescriptor::CPPTYPE_BOOL: reflection->SetBool(message, f, reflection->GetBool(*message, f)); break;
      case FieldDescriptor::CPPTYPE_ENUM: reflection->SetEnum(message, f, reflection->GetEnum(*message, f)); break;
      case FieldDescriptor::CPPTYPE_STRING:
        reflection->SetString(message, f, reflection->GetString(*message, f));
        break;
      default: break;
    }
  }
}

namespace {

// The message with every default spelled out, less the excluded fields.
std::string MaterializedText(const Message& message, const std::vector<std::string>& excluded_fields) {
  std::unique_ptr<Message> full(message.New());
  full->CopyFrom(message);
  MaterializeDefaults(full.get());
  for (const std::string& path : excluded_fields) {
    std::string error;
    const std::optional<FieldAt> at = ResolveFieldPath(full.get(), path, &error);
    if (!at) throw std::invalid_argument("ConfigFingerprint: no field '" + path + "' (" + error + ")");
    at->message->GetReflection()->ClearField(at->message, at->field);
  }
  TextFormat::Printer printer;
  std::string out;
  printer.PrintToString(*full, &out);
  return out;
}

}  // namespace

std::string ConfigToText(const Message& message) { return MaterializedText(message, {}); }

std::string ConfigFingerprint(const Message& message) { return ConfigFingerprint(message, {}); }

std::string ConfigFingerprint(const Message& message, const std::vector<std::string>& excluded_fields) {
  return HashHex(Hash64(MaterializedText(message, excluded_fields)));
}

namespace {
void ListFields(const Descriptor* descriptor, const std::string& prefix, int depth, std::vector<std::string>* out) {
  if (depth > 6) return;
  for (int i = 0; i < descriptor->field_count(); ++i) {
    const FieldDescriptor* field = descriptor->field(i);
    const std::string path = prefix.empty() ? field->name() : prefix + "." + field->name();
    if (field->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      ListFields(field->message_type(), path, depth + 1, out);
      continue;
    }
    std::string line = path + " (" + std::string(field->type_name());
    if (field->is_repeated()) {
      line += ", repeated";
    } else if (field->has_default_value()) {
      std::string value;
      switch (field->cpp_type()) {
        case FieldDescriptor::CPPTYPE_STRING: value = "\"" + field->default_value_string() + "\""; break;
        case FieldDescriptor::CPPTYPE_BOOL: value = field->default_value_bool() ? "true" : "false"; break;
        case FieldDescriptor::CPPTYPE_DOUBLE: value = std::to_string(field->default_value_double()); break;
        case FieldDescriptor::CPPTYPE_FLOAT: value = std::to_string(field->default_value_float()); break;
        case FieldDescriptor::CPPTYPE_INT32: value = std::to_string(field->default_value_int32()); break;
        case FieldDescriptor::CPPTYPE_INT64: value = std::to_string(field->default_value_int64()); break;
        case FieldDescriptor::CPPTYPE_UINT32: value = std::to_string(field->default_value_uint32()); break;
        case FieldDescriptor::CPPTYPE_UINT64: value = std::to_string(field->default_value_uint64()); break;
        case FieldDescriptor::CPPTYPE_ENUM: value = field->default_value_enum()->name(); break;
        default: break;
      }
      line += ", default " + value;
    }
    out->push_back(line + ")");
  }
}
}  // namespace

std::vector<std::string> ListConfigFields(const Descriptor* descriptor) {
  std::vector<std::string> out;
  ListFields(descriptor, "", 0, &out);
  return out;
}

}  // namespace lift
