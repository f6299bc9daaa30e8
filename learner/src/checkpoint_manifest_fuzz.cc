// libFuzzer target: ParseCheckpointManifest, the first thing `--resume`
// reads from a checkpoint directory that a crash, a full disk or a person
// may have damaged.
//
// Properties: it never throws or crashes; an accepted manifest names only
// plain, distinct file names including every required file, and prints to
// text that parses back to the same manifest.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <string>

#include <google/protobuf/text_format.h>

#include "lift/learner/checkpoint_manifest.h"
#include "lift/testing/fuzz.h"

using lift::testing::Require;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto parsed = lift::learner::ParseCheckpointManifest(text);
  if (!parsed.ok()) return 0;
  std::set<std::string> paths;
  for (const auto& f : parsed->files()) {
    Require(!f.path().empty() && f.path().find('/') == std::string::npos && f.path() != "..", "only plain file names");
    Require(paths.insert(f.path()).second, "distinct file names");
  }
  for (const char* required : lift::learner::kCheckpointFiles) Require(paths.count(required) == 1, "required files");
  std::string printed;
  Require(google::protobuf::TextFormat::PrintToString(*parsed, &printed), "prints");
  auto again = lift::learner::ParseCheckpointManifest(printed);
  Require(again.ok(), "the printed manifest parses");
  Require(again->SerializeAsString() == parsed->SerializeAsString(), "printing keeps the manifest");
  return 0;
}
