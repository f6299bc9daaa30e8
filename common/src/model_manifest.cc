#include "lift/common/model_manifest.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "lift/common/hash.h"
#include "lift/common/strings.h"

namespace lift {
namespace {

const std::set<std::string>& RequiredKeys() {
  static const std::set<std::string> keys = {"kind",         "file",    "fingerprint", "bytes",
                                             "content_hash", "command", "commit"};
  return keys;
}

// The shortest text that reads back as the same double.
std::string ShortestDouble(double v) {
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

}  // namespace

Result<ModelManifest> ParseModelManifest(const std::string& text) {
  std::map<std::string, std::string*> strings;
  ModelManifest m;
  strings["kind"] = &m.kind;
  strings["file"] = &m.file;
  strings["fingerprint"] = &m.fingerprint;
  strings["content_hash"] = &m.content_hash;
  strings["command"] = &m.command;
  strings["commit"] = &m.commit;
  strings["data"] = &m.data;
  strings["quality"] = &m.quality;
  strings["created"] = &m.created;
  std::set<std::string> seen;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::string t = TrimSpace(line);
    if (t.empty() || t[0] == '#') continue;
    const size_t colon = t.find(':');
    const std::string where = "line " + std::to_string(n) + ": ";
    if (colon == std::string::npos) return Status::InvalidArgument(where + "expected 'key: value'");
    const std::string key = TrimSpace(t.substr(0, colon));
    const std::string value = TrimSpace(t.substr(colon + 1));
    if (!seen.insert(key).second) return Status::InvalidArgument(where + "repeated key '" + key + "'");
    if (key == "bytes") {
      // Digits only, within 64 bits: a double cast to uint64_t is undefined
      // past 2^64 (the fuzzer's "bytes: 1.9e33").
      errno = 0;
      const unsigned long long v = std::strtoull(value.c_str(), nullptr, 10);
      if (value.empty() || !std::all_of(value.begin(), value.end(), [](char c) { return c >= '0' && c <= '9'; }) ||
          errno == ERANGE) {
        return Status::InvalidArgument(where + "bytes must be a whole number of bytes, not '" + value + "'");
      }
      m.bytes = static_cast<uint64_t>(v);
      continue;
    }
    if (key == "training_seconds") {
      char* end = nullptr;
      const double v = std::strtod(value.c_str(), &end);
      if (value.empty() || end == nullptr || *end != '\0' || !std::isfinite(v) || v < 0) {
        return Status::InvalidArgument(where + "training_seconds must be a number >= 0, not '" + value + "'");
      }
      m.training_seconds = v;
      continue;
    }
    auto it = strings.find(key);
    if (it == strings.end()) return Status::InvalidArgument(where + "unknown key '" + key + "'");
    *it->second = value;
  }
  for (const auto& key : RequiredKeys()) {
    if (!seen.count(key)) return Status::InvalidArgument("missing required key '" + key + "'");
  }
  if (m.content_hash.size() != 16) {
    return Status::InvalidArgument("content_hash must be 16 hex digits, not '" + m.content_hash + "'");
  }
  return m;
}

std::string FormatModelManifest(const ModelManifest& m) {
  std::ostringstream o;
  o << "# A shipped model file (docs/models.md); `./deploy/lift models` rebuilds it.\n"
    << "kind: " << m.kind << "\n"
    << "file: " << m.file << "\n"
    << "fingerprint: " << m.fingerprint << "\n"
    << "bytes: " << m.bytes << "\n"
    << "content_hash: " << m.content_hash << "\n"
    << "command: " << m.command << "\n"
    << "commit: " << m.commit << "\n"
    << "data: " << m.data << "\n"
    << "training_seconds: " << ShortestDouble(m.training_seconds) << "\n"
    << "quality: " << m.quality << "\n"
    << "created: " << m.created << "\n";
  return o.str();
}

Result<std::string> FileContentHash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::NotFound("cannot open " + path);
  Hasher h;
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof(buf));
    if (in.gcount() > 0) h.Update(buf, static_cast<size_t>(in.gcount()));
  }
  if (in.bad()) return Status::Internal("read error in " + path);
  return HashHex(h.Digest());
}

Status VerifyModelFile(const ModelManifest& m, const std::string& path, const std::string& fingerprint) {
  if (m.fingerprint != fingerprint) {
    return Status::InvalidArgument("the manifest is for fingerprint " + m.fingerprint + ", the config defines " +
                                   fingerprint);
  }
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return Status::NotFound("no model file " + path);
  const uint64_t size = static_cast<uint64_t>(in.tellg());
  if (size != m.bytes) {
    return Status::InvalidArgument(path + " has " + std::to_string(size) + " bytes, the manifest says " +
                                   std::to_string(m.bytes));
  }
  auto hash = FileContentHash(path);
  if (!hash.ok()) return hash.status();
  if (*hash != m.content_hash) {
    return Status::InvalidArgument(path + " has content hash " + *hash + ", the manifest says " + m.content_hash);
  }
  return Status::Ok();
}

}  // namespace lift
