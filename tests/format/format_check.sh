#!/usr/bin/env bash
# Every tracked C++ file (.cc, .h) follows the repository's .clang-format:
# lists each file that does not, with the fix (clang-format -i FILE).
set -euo pipefail
cd "${LIFT_SOURCE_DIR:?run through ctest}"
fmt="$(command -v clang-format-14 || command -v clang-format || true)"
[ -n "$fmt" ] || { echo "clang-format is not installed (./deploy/lift setup installs it)"; exit 1; }
if ! git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  echo "not a git checkout: the tracked files are unknown"; exit 1
fi
mapfile -t files < <(git ls-files '*.cc' '*.h')
[ "${#files[@]}" -gt 0 ] || { echo "no C++ files found"; exit 1; }
bad=()
for f in "${files[@]}"; do
  "$fmt" --style=file --dry-run --Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if [ "${#bad[@]}" -gt 0 ]; then
  echo "${#bad[@]} of ${#files[@]} files do not follow .clang-format; fix with:"
  printf '  %s -i %s\n' "$fmt" "${bad[@]}"
  exit 1
fi
echo "${#files[@]} files follow .clang-format ($("$fmt" --version))"
