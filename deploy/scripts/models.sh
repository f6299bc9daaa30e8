#!/usr/bin/env bash
# What `./deploy/lift models` executes after the build: rebuilds every model
# file the repository ships (deploy/models/) from scratch for a preset's
# config, measures each one's quality, and writes its manifest (fingerprint,
# exact command, commit, data, training time, quality). See docs/models.md.
#
#   ./deploy/lift models [--preset default] [--config FILE] [--only vlm|prior]
#
# The prior takes about half an hour on 2 cores, the video-text model about
# ten minutes; both run side by side, one torch thread each, unless the
# reward model learns from rollouts of the prior (then the prior first).
set -euo pipefail

ROOT="${LIFT_ROOT:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}"
BUILD="${LIFT_BUILD:-$ROOT/build}"
BIN="$BUILD/bin"
say() { printf '\033[1mlift models:\033[0m %s\n' "$*" >&2; }
die() { printf '\033[1;31mlift models: error:\033[0m %s\n' "$1" >&2; exit "${2:-1}"; }

preset=default
config=""
only=""
while [ $# -gt 0 ]; do
  case "$1" in
    --preset) preset="$2"; shift 2 ;;
    --config) config="$2"; shift 2 ;;
    --only) only="$2"; shift 2 ;;
    -h|--help) sed -n '2,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown option '$1' (see --help)" 2 ;;
  esac
done
[ -n "$config" ] || config="deploy/configs/$preset.textproto"
cd "$ROOT"
[ -f "$config" ] || die "config '$config' not found" 2
for b in lift-vlm lift-prior lift-models; do
  [ -x "$BIN/$b" ] || die "$BIN/$b is missing: the build did not produce it"
done
out="deploy/models"
work="runs/models-build"
mkdir -p "$out" "$work"
commit="$(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
[ -z "$(git status --porcelain -- common actors learner reward_server msgs 2>/dev/null)" ] ||
  commit="$commit+uncommitted"

vlm_key="$("$BIN/lift-vlm" --config "$config" fingerprint)"
prior_key="$("$BIN/lift-prior" --config "$config" fingerprint)"
vlm_file="$out/vlm-$vlm_key.pt"
prior_file="$out/prior-$prior_key.blob"
sets=(--set torch_threads=1 --set "run_dir=$work")
vlm_cmd=("$BIN/lift-vlm" --config "$config" "${sets[@]}" train --half --out "$vlm_file.partial"
  --metrics "$work/vlm.metrics" --prior "$prior_file")
prior_cmd=("$BIN/lift-prior" --config "$config" "${sets[@]}" train --out "$prior_file.partial")

# A manifest's command as one would type it in the checkout (paths relative to it).
as_typed() { local s="$*"; s="${s%.partial}"; s="${s//.partial /" "}"; echo "${s//$ROOT\//}"; }

pids=()
start() {  # start NAME CMD...: in the background, timed, log under $work
  local name="$1"
  shift
  say "training $name: $* (log $work/$name.log)"
  ( start_s=$(date +%s); "$@" >"$work/$name.log" 2>&1; rc=$?
    echo "$(( $(date +%s) - start_s ))" >"$work/$name.seconds"; exit $rc ) &
  pids+=($!)
}
trap 'kill "${pids[@]}" 2>/dev/null; say "interrupted (the prior resumes from $prior_file.partial.train)"; exit 130' INT TERM
# A reward model trained on rollouts of the prior (reward.training.
# prior_episodes > 0) waits for the prior; otherwise both run side by side.
vlm_needs_prior="$("$BIN/lift-vlm" --config "$config" fingerprint --needs-prior)"
wait_all() { for p in "${pids[@]}"; do wait "$p" || die "a training failed (logs in $work)"; done; pids=(); }
# The freshly trained prior replaces the file (also a shipped one of the same key).
move_prior() { if [ -f "$prior_file.partial" ]; then mv "$prior_file.partial" "$prior_file"; fi; }
[ "$only" = "vlm" ] || start prior "${prior_cmd[@]}"
if [ "$only" != "prior" ]; then
  if [ "$vlm_needs_prior" = 1 ]; then
    wait_all
    move_prior
    [ -f "$prior_file" ] || die "the reward model needs the prior $prior_file: build it first (--only prior)"
  fi
  start vlm "${vlm_cmd[@]}"
fi
wait_all

if [ "$only" != "prior" ]; then
  mv "$vlm_file.partial" "$vlm_file"
  "$BIN/lift-vlm" --config "$config" --set torch_threads=2 report --model "$vlm_file" --out "$work/vlm-report" \
    >"$work/vlm-report.log" 2>&1 || die "lift-vlm report failed ($work/vlm-report.log)"
  metric() { grep -F "| $1" "$work/vlm-report/report.md" | head -1 | awk -F'|' '{gsub(/ /, "", $3); print $3}'; }
  quality="lift-vlm report (held-out evaluation world seeds): mean per-task ROC-AUC $(metric 'mean per-task ROC-AUC'),"
  quality+=" R@1 among the 8 human instructions $(metric 'R@1 among the 8')"
  quality+=", R@1 with held-out paraphrases $(metric 'R@1 with held-out paraphrases')"
  "$BIN/lift-models" write --kind vlm --file "$vlm_file" --fingerprint "$vlm_key" \
    --command "$(as_typed "${vlm_cmd[@]}")" --commit "$commit" \
    --data "$(grep -oE 'data: [0-9]+ episodes.*' "$work/vlm.log" | tail -1 | sed 's/^data: //'): captioned clips of the scripted agents$([ "$vlm_needs_prior" = 1 ] && echo " and of rollouts of the prior $prior_file") (reward.training)" \
    --training-seconds "$(cat "$work/vlm.seconds")" --quality "$quality" --out "$out/vlm-$vlm_key.manifest" >/dev/null
  say "shipped $vlm_file ($quality)"
fi
if [ "$only" != "vlm" ]; then
  move_prior
  "$BIN/lift-prior" --config "$config" --set torch_threads=2 eval --model "$prior_file" \
    >"$work/prior-eval.md" 2>"$work/prior-eval.log" || die "lift-prior eval failed ($work/prior-eval.log)"
  mean="$(grep -E '^mean ' "$work/prior-eval.md" | head -1 | awk '{print $2}')"
  bc="$(grep -E 'behaviour cloning:' "$work/prior.log" | tail -1 | sed -E 's/.*behaviour cloning: //')"
  "$BIN/lift-models" write --kind prior --file "$prior_file" --fingerprint "$prior_key" \
    --command "$(as_typed "${prior_cmd[@]}")" --commit "$commit" \
    --data "$(grep -E 'play data:' "$work/prior.log" | tail -1 | sed -E 's/.*play data: //')" \
    --training-seconds "$(cat "$work/prior.seconds")" \
    --quality "zero-shot success (lift-prior eval, 20 episodes x 8 setups, evaluation seeds) $mean; cloning $bc" \
    --out "$out/prior-$prior_key.manifest" >/dev/null
  say "shipped $prior_file (zero-shot $mean)"
fi
say "done; commit deploy/models/ (git add deploy/models) to ship them"
