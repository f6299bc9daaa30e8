// Entry point of lift-dds-probe (see probe.cc).
#pragma once

namespace lift::dds::probe {
int ProbeMain(int argc, char** argv);
}  // namespace lift::dds::probe
