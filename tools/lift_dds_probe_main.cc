#include "probe.h"

int main(int argc, char** argv) { return lift::dds::probe::ProbeMain(argc, argv); }
