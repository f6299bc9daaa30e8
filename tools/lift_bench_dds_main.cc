#include "bench.h"

int main(int argc, char** argv) { return lift::dds::probe::BenchMain(argc, argv); }
