# Every tracked .cc/.h follows .clang-format (a shell test, no build needed).
lift_add_shell_test(NAME lift_format_check SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/format_check.sh
  TIMEOUT 120 LABELS format)
