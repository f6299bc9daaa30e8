#!/usr/bin/env bash
# The shipped model files (deploy/models/) are the ones `./deploy/lift run`
# uses only while the default config's fingerprints equal their manifests'.
# A new config field that a fingerprint spells out renames the key, and the
# default run silently trains its own models again (measured once: a field
# added to reward.* changed the video-text key). This test catches that.
set -euo pipefail
ROOT="${LIFT_SOURCE_DIR:?run through ctest}"
BIN="${LIFT_BIN_DIR:?run through ctest}"
config="$ROOT/deploy/configs/default.textproto"
checked=0
for manifest in "$ROOT"/deploy/models/*.manifest; do
  kind="$(sed -n 's/^kind: *//p' "$manifest")"
  shipped="$(sed -n 's/^fingerprint: *//p' "$manifest")"
  case "$kind" in
    vlm | prior) ;;
    *) echo "FAIL: $manifest: unknown kind '$kind'"; exit 1 ;;
  esac
  now="$("$BIN/lift-$kind" --config "$config" fingerprint)"
  if [ "$now" != "$shipped" ]; then
    echo "FAIL: $manifest ships $kind key $shipped, the default config now defines $now"
    echo "      (a config field the fingerprint spells out changed; see docs/models.md)"
    exit 1
  fi
  # The file itself: size and content hash as the manifest says (what the run checks).
  if ! "$BIN/lift-models" verify --manifest "$manifest" --fingerprint "$now" >/dev/null; then
    echo "FAIL: $manifest does not verify its file (lift-models verify)"
    exit 1
  fi
  echo "ok: $kind $now"
  checked=$((checked + 1))
done
[ "$checked" -ge 2 ] || { echo "FAIL: expected a vlm and a prior manifest, found $checked"; exit 1; }
