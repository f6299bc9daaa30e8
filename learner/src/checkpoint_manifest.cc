#include "lift/learner/checkpoint_manifest.h"

#include <iterator>
#include <set>

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

namespace lift::learner {
namespace {

// Keeps the first parse error instead of protobuf's default of logging it.
class FirstError : public google::protobuf::io::ErrorCollector {
 public:
  void AddError(int line, int column, const std::string& message) override {
    if (first.empty()) first = "line " + std::to_string(line + 1) + ": " + message;
  }
  std::string first;
};

}  // namespace

Result<checkpoint::CheckpointManifest> ParseCheckpointManifest(const std::string& text) {
  return ParseCheckpointManifest(text, {std::begin(kCheckpointFiles), std::end(kCheckpointFiles)});
}

Result<checkpoint::CheckpointManifest> ParseCheckpointManifest(const std::string& text,
                                                               const std::vector<std::string>& required_files) {
  checkpoint::CheckpointManifest m;
  FirstError errors;
  google::protobuf::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  if (!parser.ParseFromString(text, &m)) {
    return Status::InvalidArgument("manifest does not parse: " + errors.first);
  }
  std::set<std::string> paths;
  for (const auto& f : m.files()) {
    const std::string& p = f.path();
    if (p.empty() || p == "." || p == ".." || p.find('/') != std::string::npos || p.find('\0') != std::string::npos) {
      return Status::InvalidArgument("manifest names a file outside its directory: '" + p + "'");
    }
    if (!paths.insert(p).second) return Status::InvalidArgument("manifest lists '" + p + "' twice");
  }
  for (const std::string& required : required_files) {
    if (!paths.count(required)) return Status::InvalidArgument("manifest does not list " + required);
  }
  return m;
}

}  // namespace lift::learner
