// Loading protobuf text-format configuration with file:line errors.
//
//   lift::config::RunConfig cfg;
//   ConfigSource src = LoadTextConfig("run.textproto", {"learner.iterations=3"}, &cfg);
//   if (cfg.learner().iterations() == 0)
//     throw ConfigError(src.Where("learner.iterations"), "must be > 0");
//
// Unknown fields, syntax errors and bad values throw ConfigError carrying
// "file:line: reason"; RunMain (cli.h) turns it into exit code 2.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <google/protobuf/message.h>

namespace lift {

class ConfigError : public std::runtime_error {
 public:
  // where: "file:line" (or "--set path" / "<defaults>").
  ConfigError(const std::string& where, const std::string& reason)
      : std::runtime_error(where + ": " + reason), where_(where), reason_(reason) {}
  const std::string& where() const { return where_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string where_;
  std::string reason_;
};

// Where each set field came from, to point errors at the right line.
class ConfigSource {
 public:
  // "file:line" of the field at a dotted path ("learner.ppo.clip"), the
  // --set override that set it, or "<path> (default)" when nobody set it.
  std::string Where(const std::string& field_path) const;
  const std::string& file() const { return file_; }

 private:
  friend ConfigSource LoadTextConfig(const std::string&, const std::vector<std::string>&, google::protobuf::Message*);
  friend ConfigSource ParseTextConfig(const std::string&, const std::string&, const std::vector<std::string>&,
                                      google::protobuf::Message*);
  std::string file_;
  std::map<std::string, int> lines_;              // dotted path -> 1-based line
  std::map<std::string, std::string> overrides_;  // dotted path -> "--set ..."
};

// Parses `path` (empty: nothing, all defaults) into `message`, then applies
// overrides "a.b.c=value" (value in text-format syntax; strings may be bare).
// Throws ConfigError on any problem.
ConfigSource LoadTextConfig(const std::string& path, const std::vector<std::string>& overrides,
                            google::protobuf::Message* message);
// Same, from text already in memory; `name` is used in error locations.
ConfigSource ParseTextConfig(const std::string& name, const std::string& text,
                             const std::vector<std::string>& overrides, google::protobuf::Message* message);

// Applies one "a.b.c=value" override. Throws ConfigError naming the override.
void ApplyOverride(const std::string& override_text, google::protobuf::Message* message);

// Sets every unset singular field, in nested messages too, to its default
// value explicitly, so "absent" and "spelled out as the default" compare and
// print the same. For non-recursive message types (configs): it descends
// into every singular message field.
void MaterializeDefaults(google::protobuf::Message* message);

// The message as text format with every field, defaults included (for
// logging the resolved config and for --help listings).
std::string ConfigToText(const google::protobuf::Message& message);

// 16 hex digits identifying the message's content with defaults
// materialized: the same for any spelling of the same values (comments,
// order, defaults written out or not). Used as a cache key for trained models.
std::string ConfigFingerprint(const google::protobuf::Message& message);
// The same with fields ("a.b" paths) left out after the defaults are spelled:
// fields added later that do not define the model (a new model kind's
// options), so the keys of shipped model files stay what they were.
std::string ConfigFingerprint(const google::protobuf::Message& message,
                              const std::vector<std::string>& excluded_fields);

// One line per field: "learner.ppo.clip (double, default 0.2): <comment>"
// from the descriptors (comments are not in descriptors; callers may add
// docs). Used by --help-config.
std::vector<std::string> ListConfigFields(const google::protobuf::Descriptor* descriptor);

}  // namespace lift
