// libFuzzer target: ParseModelManifest, which decides whether a run may use
// a shipped model file instead of training its own.
//
// Properties: it never throws or crashes; an accepted manifest formats to
// text that parses back to the same values.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "lift/common/model_manifest.h"
#include "lift/testing/fuzz.h"

using lift::testing::Require;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  lift::Result<lift::ModelManifest> m = lift::ParseModelManifest(text);
  if (!m.ok()) return 0;
  const std::string printed = lift::FormatModelManifest(*m);
  lift::Result<lift::ModelManifest> again = lift::ParseModelManifest(printed);
  Require(again.ok(), "the formatted manifest parses", printed);
  const lift::ModelManifest& a = *m;
  const lift::ModelManifest& b = *again;
  Require(a.kind == b.kind && a.file == b.file && a.fingerprint == b.fingerprint && a.bytes == b.bytes &&
              a.content_hash == b.content_hash && a.command == b.command && a.commit == b.commit && a.data == b.data &&
              a.training_seconds == b.training_seconds && a.quality == b.quality && a.created == b.created,
          "formatting keeps every value", printed);
  return 0;
}
