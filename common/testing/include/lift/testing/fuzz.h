// For libFuzzer targets (*_fuzz.cc): a property that does not hold prints
// what was violated and the input's context, then aborts, which libFuzzer
// reports as a crash and saves the input. Header-only, no dependencies.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>

namespace lift::testing {

inline void Require(bool holds, const char* property, const std::string& context = "") {
  if (holds) return;
  std::fprintf(stderr, "property violated: %s\n%s\n", property, context.c_str());
  std::abort();
}

}  // namespace lift::testing
