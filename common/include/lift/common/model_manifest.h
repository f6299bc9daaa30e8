// Manifests of the model files the repository ships (deploy/models/): what
// a run checks before it uses a shipped file instead of training its own,
// and what it takes to rebuild the file from scratch.
//
// Format: one "key: value" per line ('#' comments, blank lines ignored);
// required keys kind, file, fingerprint, bytes, content_hash, command,
// commit; optional data, training_seconds, quality, created. content_hash
// is lift::Hash64 (kHashName) of the whole file, 16 hex digits; fingerprint
// the config fingerprint of the model (`lift-prior fingerprint`,
// `lift-vlm fingerprint`), so a run whose config defines another model never
// takes this one.
#pragma once

#include <cstdint>
#include <string>

#include "lift/common/status.h"

namespace lift {

struct ModelManifest {
  std::string kind;         // "prior", "vlm"
  std::string file;         // file name beside the manifest
  std::string fingerprint;  // config fingerprint the file was trained for
  uint64_t bytes = 0;
  std::string content_hash;
  std::string command;  // exact command that rebuilds it
  std::string commit;   // source commit it was trained at
  std::string data;     // what it was trained on
  double training_seconds = 0;
  std::string quality;  // its quality report, one line
  std::string created;  // UTC date
};

// InvalidArgument("<line N>: reason") on a malformed line, an unknown or
// repeated key, a missing required key or a bad number.
Result<ModelManifest> ParseModelManifest(const std::string& text);
std::string FormatModelManifest(const ModelManifest& manifest);

// Ok when `path` has the manifest's size and content hash and the manifest
// was written for `fingerprint`; otherwise InvalidArgument naming what
// differs (NotFound when the file is missing).
Status VerifyModelFile(const ModelManifest& manifest, const std::string& path, const std::string& fingerprint);

// lift::Hash64 of a whole file as 16 hex digits; NotFound / Internal on
// read errors.
Result<std::string> FileContentHash(const std::string& path);

}  // namespace lift
