// Config validation with file:line errors for the policy, PPO and prior
// sections (ConfigError at "<prefix>.<field>").
#pragma once

#include <string>

#include "lift/common/config.h"
#include "lift/common/status.h"
#include "policy_config.pb.h"

namespace lift::policy {

// status comes from a Validate*Config ("field: reason"); throws
// ConfigError(source.Where(prefix + "." + field), reason) when not ok.
void ThrowIfInvalid(const Status& status, const lift::ConfigSource& source, const std::string& prefix);
// InvalidArgument "field: reason" for a bad prior section.
Status ValidatePriorConfig(const lift::config::PriorConfig& cfg);

}  // namespace lift::policy
