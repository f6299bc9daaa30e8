#!/usr/bin/env bash
# Checks the lock annotations (lift/common/thread_annotations.h) with
# clang's thread-safety analysis: every translation unit that uses them,
# compiled -fsyntax-only with the flags of the normal build
# (build/compile_commands.json), -Wthread-safety as an error. Needs clang
# (Debian: clang-14) and a configured build dir; builds nothing.
#
#   deploy/scripts/thread_safety.sh [BUILD_DIR]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="${1:-${LIFT_BUILD_DIR:-$ROOT/build}}"
CLANG="${CLANGXX:-$(command -v clang++-14 || command -v clang++ || true)}"
[ -n "$CLANG" ] || { echo "thread_safety: clang++ not found (apt-get install clang-14)" >&2; exit 2; }
[ -f "$BUILD/compile_commands.json" ] || { echo "thread_safety: no $BUILD/compile_commands.json (configure first)" >&2; exit 2; }
cd "$ROOT"
# The annotated headers and everything that includes one of them directly.
headers='thread_annotations\.h|batch_queue\.h|workers\.h|status_publisher\.h'
mapfile -t files < <(git ls-files '*.cc' | xargs grep -lE "#include \"lift/(common|dds)/($headers)\"" | sort)
python3 - "$CLANG" "$BUILD/compile_commands.json" "${files[@]}" <<'PY'
import json, shlex, subprocess, sys
clang, db, files = sys.argv[1], sys.argv[2], set(sys.argv[3:])
entries = [e for e in json.load(open(db)) if any(e["file"].endswith("/" + f) for f in files)]
failed = 0
for e in entries:
    args, skip = [], False
    for a in shlex.split(e["command"])[1:]:
        if skip:
            skip = False
            continue
        if a in ("-MF", "-MT", "-o"):
            skip = True
            continue
        if a in ("-c", "-MD", e["file"]) or a.startswith("-Winvalid-pch") or "cmake_pch" in a:
            continue
        args.append(a)
    # GCC's precompiled header is not clang's: drop -include of the PCH.
    clean, skip = [], False
    for a in args:
        if skip:
            skip = False
            continue
        if a == "-include":
            skip = True
            continue
        clean.append(a)
    cmd = [clang, "-fsyntax-only", "-Wthread-safety", "-Werror=thread-safety", "-Wno-unknown-warning-option",
           "-Wno-error"] + clean + ["-Werror=thread-safety", e["file"]]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=e["directory"])
    ok = r.returncode == 0
    failed += 0 if ok else 1
    print(("ok   " if ok else "FAIL ") + e["file"])
    if not ok:
        print(r.stderr[-4000:])
print(f"thread_safety: {len(entries) - failed}/{len(entries)} translation units clean")
sys.exit(1 if failed else 0)
PY
