// Test-only: the MineCLIP reference fixtures written by the independent
// Python implementation (tests/mineclip/mineclip_reference.py, Debian's
// python3-torch), generated once per version of the script into
// $LIFT_BIN_DIR/../test-fixtures/ and shared by the test processes.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "lift/common/hash.h"
#include "lift/reward/mineclip.h"

namespace lift::reward::testing {

inline std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The fixture directory for `sizes` ("small", "full" or "small,full");
// throws std::runtime_error with the reason (python3-torch missing, the
// script failed: its output) so a test fails, never skips.
inline std::string MineClipFixture(const std::string& sizes) {
  namespace fs = std::filesystem;
  const char* src = std::getenv("LIFT_SOURCE_DIR");
  const char* bin = std::getenv("LIFT_BIN_DIR");
  if (src == nullptr || bin == nullptr) {
    throw std::runtime_error("LIFT_SOURCE_DIR / LIFT_BIN_DIR unset: run the test through ctest");
  }
  const std::string script = std::string(src) + "/tests/mineclip/mineclip_reference.py";
  const std::string text = ReadAll(script);
  if (text.empty()) throw std::runtime_error("cannot read " + script);
  const fs::path dir = fs::path(bin).parent_path() / "test-fixtures" /
                       ("mineclip-" + HashHex(Hash64(text)) + "-" + (sizes == "small" ? "small" : "full"));
  if (fs::exists(dir / "done")) return dir.string();
  if (std::system("/usr/bin/python3 -c 'import torch' >/dev/null 2>&1") != 0) {
    throw std::runtime_error(
        "the MineCLIP reference needs Debian's python3-torch for /usr/bin/python3 (apt-get install "
        "python3-torch; ./deploy/lift setup installs it)");
  }
  const fs::path tmp = dir.string() + ".tmp." + std::to_string(::getpid());
  fs::create_directories(tmp);
  const std::string log = (tmp / "python.log").string();
  const std::string cmd = "/usr/bin/python3 '" + script + "' --out '" + tmp.string() + "' --sizes " +
                          (sizes == "small" ? "small" : "small,full") + " > '" + log + "' 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    throw std::runtime_error("mineclip_reference.py failed:\n" + ReadAll(log));
  }
  std::ofstream(tmp / "done") << "ok\n";
  std::error_code ec;
  fs::rename(tmp, dir, ec);
  if (ec) fs::remove_all(tmp, ec);  // another test process won the race
  if (!fs::exists(dir / "done")) throw std::runtime_error("fixture " + dir.string() + " not written");
  return dir.string();
}

// Reference tensors (a plain dict saved by torch.save), read with
// libtorch's own unpickler so the reader under test is not involved.
inline std::map<std::string, torch::Tensor> LoadReference(const std::string& path) {
  const std::string bytes = ReadAll(path);
  const auto dict = torch::pickle_load(std::vector<char>(bytes.begin(), bytes.end())).toGenericDict();
  std::map<std::string, torch::Tensor> out;
  for (const auto& kv : dict) out[kv.key().toStringRef()] = kv.value().toTensor();
  return out;
}

// Max |a - b| relative to max(1, max |b|).
inline double MaxRelDiff(const torch::Tensor& a, const torch::Tensor& b) {
  const double scale = std::max(1.0, b.abs().max().item<double>());
  return (a.to(torch::kFloat64) - b.to(torch::kFloat64)).abs().max().item<double>() / scale;
}

// The network sizes the script used (arch.json).
inline MineClipArchitecture ArchFromJson(const std::string& path) {
  const auto j = nlohmann::json::parse(ReadAll(path));
  MineClipArchitecture a;
  a.frame_height = j.at("frame_height");
  a.frame_width = j.at("frame_width");
  a.patch = j.at("patch");
  a.vision_width = j.at("vision_width");
  a.vision_layers = j.at("vision_layers");
  a.vision_heads = j.at("vision_heads");
  a.embed_dim = j.at("embed_dim");
  a.text_width = j.at("text_width");
  a.text_layers = j.at("text_layers");
  a.text_heads = j.at("text_heads");
  a.context_length = j.at("context_length");
  a.vocab_size = j.at("vocab_size");
  a.temporal_depth = j.at("temporal_depth");
  a.temporal_heads = j.at("temporal_heads");
  a.temporal_dim_head = j.at("temporal_dim_head");
  a.temporal_max_len = j.at("temporal_max_len");
  a.temporal_ff_mult = j.at("temporal_ff_mult");
  return a;
}

}  // namespace lift::reward::testing
