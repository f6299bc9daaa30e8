// libFuzzer target: the run configuration (protobuf text format plus
// "--set a.b=value" overrides), which every process parses from a file a
// user wrote.
//
// Input: the config text, then optionally a NUL byte and overrides, one per
// line. Properties: a bad config only ever throws ConfigError (which RunMain
// turns into exit 2 with file:line); a good one prints (ConfigToText) to
// text that parses back to the same fingerprint.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "lift/common/config.h"
#include "lift/testing/fuzz.h"
#include "run_config.pb.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  const size_t nul = input.find('\0');
  const std::string text = input.substr(0, nul);
  std::vector<std::string> overrides;
  if (nul != std::string::npos) {
    std::istringstream lines(input.substr(nul + 1));
    for (std::string line; std::getline(lines, line) && overrides.size() < 16;) overrides.push_back(line);
  }
  lift::config::RunConfig cfg;
  try {
    lift::ParseTextConfig("fuzz.textproto", text, overrides, &cfg);
  } catch (const lift::ConfigError&) {
    return 0;  // the one way a config may be refused
  }
  const std::string printed = lift::ConfigToText(cfg);
  lift::config::RunConfig again;
  try {
    lift::ParseTextConfig("printed.textproto", printed, {}, &again);
  } catch (const lift::ConfigError& e) {
    lift::testing::Require(false, "the printed config parses", std::string(e.what()) + "\n" + printed);
  }
  lift::testing::Require(lift::ConfigFingerprint(cfg) == lift::ConfigFingerprint(again),
                         "printing keeps the config's fingerprint", printed);
  return 0;
}
