// lift-models: the manifests of shipped model files (deploy/models/).
//
//   lift-models verify --manifest M --fingerprint KEY   exit 0 when the file
//       beside M matches it and was trained for KEY; 1 with the reason.
//   lift-models write --kind K --file F --fingerprint KEY --command CMD
//       --commit C [--data D] [--training-seconds S] [--quality Q] --out M
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>

#include <CLI/CLI.hpp>

#include "lift/common/files.h"
#include "lift/common/model_manifest.h"

int main(int argc, char** argv) {
  CLI::App app{"lift-models: manifests of shipped model files (docs/models.md)"};
  std::string manifest_path, fingerprint, out;
  lift::ModelManifest m;
  auto* verify = app.add_subcommand("verify", "check a shipped file against its manifest and a config");
  verify->add_option("--manifest", manifest_path, "manifest file")->required();
  verify->add_option("--fingerprint", fingerprint, "the config's model fingerprint")->required();
  auto* write = app.add_subcommand("write", "write the manifest of a model file");
  write->add_option("--kind", m.kind, "prior | vlm")->required();
  write->add_option("--file", m.file, "the model file (the manifest names it by file name)")->required();
  write->add_option("--fingerprint", m.fingerprint, "config fingerprint it was trained for")->required();
  write->add_option("--command", m.command, "exact command that rebuilds it")->required();
  write->add_option("--commit", m.commit, "source commit")->required();
  write->add_option("--data", m.data, "training data");
  write->add_option("--training-seconds", m.training_seconds, "wall time of the training");
  write->add_option("--quality", m.quality, "quality report (one line)");
  write->add_option("--out", out, "manifest path")->required();
  app.require_subcommand(1);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (*verify) {
      auto text = lift::ReadFile(manifest_path);
      if (!text.ok()) {
        std::fprintf(stderr, "lift-models: %s\n", text.status().ToString().c_str());
        return 1;
      }
      auto parsed = lift::ParseModelManifest(*text);
      if (!parsed.ok()) {
        std::fprintf(stderr, "lift-models: %s: %s\n", manifest_path.c_str(), parsed.status().ToString().c_str());
        return 1;
      }
      const auto file = std::filesystem::path(manifest_path).parent_path() / parsed->file;
      lift::Status s = lift::VerifyModelFile(*parsed, file.string(), fingerprint);
      if (!s.ok()) {
        std::fprintf(stderr, "lift-models: %s: %s\n", manifest_path.c_str(), s.ToString().c_str());
        return 1;
      }
      std::printf("%s\n", file.string().c_str());
      return 0;
    }
    std::ifstream in(m.file, std::ios::binary | std::ios::ate);
    if (!in) {
      std::fprintf(stderr, "lift-models: no file %s\n", m.file.c_str());
      return 2;
    }
    m.bytes = static_cast<uint64_t>(in.tellg());
    auto hash = lift::FileContentHash(m.file);
    if (!hash.ok()) {
      std::fprintf(stderr, "lift-models: %s\n", hash.status().ToString().c_str());
      return 1;
    }
    m.content_hash = *hash;
    m.file = std::filesystem::path(m.file).filename().string();
    char date[32];
    const std::time_t now = std::time(nullptr);
    std::strftime(date, sizeof(date), "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
    m.created = date;
    lift::WriteFileAtomic(out, lift::FormatModelManifest(m));
    std::printf("%s\n", out.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lift-models: %s\n", e.what());
    return 1;
  }
}
