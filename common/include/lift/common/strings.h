// Small string helpers shared by the text parsers (config overrides, model
// manifests, task lists).
#pragma once

#include <string>

namespace lift {

// `s` without leading and trailing spaces, tabs, CR and LF.
std::string TrimSpace(const std::string& s);

}  // namespace lift
