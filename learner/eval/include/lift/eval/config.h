// EvalConfig checks and method presets.
//
// A method preset (deploy/configs/methods/<method>.textproto) is an overlay:
// a partial RunConfig with only what the method changes. ComposeConfig puts
// it over a base run config (deploy/configs/*.textproto): fields set in the
// overlay replace the base's (repeated fields as a whole, messages field by
// field), then the --set overrides apply. The result is a complete file
// that every lift process loads with --config.
#pragma once

#include <string>
#include <vector>

#include "lift/common/config.h"

namespace lift::config {
class RunConfig;
}

namespace lift::eval {

// Throws ConfigError naming the field (via source when given).
void ValidateEvalConfig(const lift::config::RunConfig& cfg, const ConfigSource* source = nullptr);

// Overlay semantics described above (reflection, any message type).
void OverlayMessage(const google::protobuf::Message& overlay, google::protobuf::Message* base);

// Loads base (empty: all defaults) and overlay (empty: none), overlays,
// applies overrides. Throws ConfigError with the file:line of the failing
// file or override.
lift::config::RunConfig ComposeConfig(const std::string& base_path, const std::string& overlay_path,
                                      const std::vector<std::string>& overrides);
// Text format of the set fields (a complete config file), with a header
// comment naming the inputs.
std::string ComposedConfigText(const lift::config::RunConfig& cfg, const std::string& base_path,
                               const std::string& overlay_path, const std::vector<std::string>& overrides);

// The methods of the paper's two tables, in table order:
// prior apt apt_vlm lift lift_oracle lift_no_stabilization lift_no_prior lift_softmax.
const std::vector<std::string>& MethodNames();
// The paper's row label ("VPT", "APT w/ MineCLIP", ...) of a method.
std::string PaperLabel(const std::string& method);

}  // namespace lift::eval
