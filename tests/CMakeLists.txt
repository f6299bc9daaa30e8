# Cross-component suites that run real processes, one folder each. Every
# suite names the binaries it runs (NEEDS), so building it builds them.
foreach(dir bridge dds e2e format launch models netns reward security)
  add_subdirectory(${dir})
endforeach()
