#!/usr/bin/env bash
# docs/architecture.md stays a true map: every library (lift_add_library)
# and binary (lift_add_binary) the build declares is named there.
set -euo pipefail
cd "${LIFT_SOURCE_DIR:?run through ctest}"
doc=docs/architecture.md
[ -f "$doc" ] || { echo "$doc is missing"; exit 1; }
mapfile -t names < <(git ls-files '*CMakeLists.txt' | xargs grep -h -o -E 'lift_add_(library|binary)\(NAME [A-Za-z0-9_-]+' |
                     sed 's/.*NAME //' | sort -u)
[ "${#names[@]}" -gt 0 ] || { echo "no libraries or binaries found in the CMake files"; exit 1; }
missing=()
for n in "${names[@]}"; do
  grep -q -F "\`$n\`" "$doc" || missing+=("$n")
done
if [ "${#missing[@]}" -gt 0 ]; then
  echo "${#missing[@]} of ${#names[@]} libraries/binaries are not in $doc (name each in backquotes):"
  printf '  %s\n' "${missing[@]}"
  exit 1
fi
echo "all ${#names[@]} libraries and binaries are in $doc"
