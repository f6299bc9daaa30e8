// Entry point of lift-bench-dds (see bench.cc).
#pragma once

namespace lift::dds::probe {
int BenchMain(int argc, char** argv);
}  // namespace lift::dds::probe
