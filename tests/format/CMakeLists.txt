# Every tracked .cc/.h follows .clang-format (a shell test, no build needed).
lift_add_shell_test(NAME lift_format_check SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/format_check.sh
  TIMEOUT 120 LABELS format)
# docs/architecture.md names every library and binary the build declares.
lift_add_shell_test(NAME lift_architecture_map SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/architecture_map.sh
  TIMEOUT 60 LABELS format)
