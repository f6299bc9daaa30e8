#!/usr/bin/env bash
# What `./deploy/lift run` executes after setup (build): prepares the
# embedded models once (cached under runs/models/ by a hash of the config
# sections that define them), launches proposer, reward server(s), learner
# and actors on this machine, prints the learner's progress lines, and stops
# everything cleanly at the end or on Ctrl-C. See docs/training.md.
#
#   ./deploy/lift run [--preset default|paper|tiny] [--config FILE]
#                     [--run-id ID] [--actors N] [--reward-servers M] [--resume]
#                     [--no-eval] [--models-only] [--security DIR]
#
# At the end it evaluates the last checkpoint and the prior alone zero-shot
# on the 8 target tasks (lift-eval, eval.episodes each) unless --no-eval.
# --models-only: prepare (train or find) the embedded models, then exit.
# --security DIR: DDS Security, each process with its role's identity
# (./deploy/lift config --security DIR makes it; see docs/reliability.md).
set -euo pipefail

ROOT="${LIFT_ROOT:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}"
BUILD="${LIFT_BUILD:-$ROOT/build}"
BIN="$BUILD/bin"

say() { printf '\033[1mlift run:\033[0m %s\n' "$*" >&2; }
die() { printf '\033[1;31mlift run: error:\033[0m %s\n' "$1" >&2; exit "${2:-1}"; }

preset=default
config=""
run_id=""
actors=""
shards=""
resume=""
eval_at_end=1
models_only=0
security=()
while [ $# -gt 0 ]; do
  case "$1" in
    --preset) preset="$2"; shift 2 ;;
    --config) config="$2"; shift 2 ;;
    --run-id) run_id="$2"; shift 2 ;;
    --actors) actors="$2"; shift 2 ;;
    --reward-servers) shards="$2"; shift 2 ;;
    --resume) resume="--resume"; shift ;;
    --no-eval) eval_at_end=0; shift ;;
    --models-only) models_only=1; shift ;;
    --security) security=(--security "${2:?--security needs a directory}"); shift 2 ;;
    -h|--help) sed -n '2,16p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown option '$1' (see --help)" 2 ;;
  esac
done
[ -n "$config" ] || config="$ROOT/deploy/configs/$preset.textproto"
[ -f "$config" ] || die "config '$config' not found (presets: $(ls "$ROOT/deploy/configs" | sed 's/.textproto//' | tr '\n' ' '))" 2
config="$(cd "$(dirname "$config")" && pwd)/$(basename "$config")"
[ -n "$run_id" ] || run_id="$preset-$(date +%Y%m%d-%H%M%S)"
[[ "$run_id" =~ ^[A-Za-z0-9_-]{1,48}$ ]] || die "run id '$run_id' must match [A-Za-z0-9_-]{1,48}" 2

# Values the config file sets for these (the defaults otherwise).
field() {  # field NAME DEFAULT: first top-level "NAME: value" in the config
  local v
  v="$(grep -E "^$1:" "$config" | head -1 | sed -E "s/^$1:[[:space:]]*//; s/\"//g; s/[[:space:]]*#.*$//")"
  echo "${v:-$2}"
}
[ -n "$actors" ] || actors="$(field num_actors 2)"
[ -n "$shards" ] || shards="$(field reward_shards 1)"

for b in lift-proposer lift-reward lift-learner lift-actor lift-vlm lift-prior; do
  [ -x "$BIN/$b" ] || die "$BIN/$b is missing: the build did not produce it"
done

cd "$ROOT"
run_dir="runs/$run_id"
models="runs/models"
mkdir -p "$run_dir/logs" "$models"
sets=(--set "run_id=$run_id" --set "run_dir=$run_dir" --set "num_actors=$actors"
      --set "reward_shards=$shards")

# --- the embedded models, trained once per model definition --------------
# The cache key covers exactly the config fields that define a model, with
# defaults spelled out, so every spelling of the same model (a preset, a
# composed method config) finds the same file.
vlm_key="$("$BIN/lift-vlm" --config "$config" "${sets[@]}" fingerprint)" || die "cannot read the config" 2
prior_key="$("$BIN/lift-prior" --config "$config" "${sets[@]}" fingerprint)" || die "cannot read the config" 2
vlm="$models/vlm-$vlm_key.pt"
prior="$models/prior-$prior_key.blob"
# The two trainings are independent; each uses torch_threads cores, so they
# run side by side when the machine has the cores for both (on 2 cores with
# torch_threads 1 that halves the first run's model time), else in turn.
threads="$(field torch_threads 1)"
cores="$(nproc 2>/dev/null || echo 1)"
# A model the repository ships (deploy/models/, docs/models.md) is used when
# its manifest verifies against this config's fingerprint: the run then
# spends its time on reinforcement learning, not on training models.
use_shipped() {  # use_shipped NAME KEY TARGET
  local manifest="$ROOT/deploy/models/$1-$2.manifest" file
  [ -f "$manifest" ] || return 1
  [ -f "$3" ] && return 0
  if file="$("$BIN/lift-models" verify --manifest "$manifest" --fingerprint "$2" 2>&1)"; then
    cp "$file" "$3.partial" && mv "$3.partial" "$3"
    say "$1: the shipped $file (manifest $manifest)"
  else
    say "warning: the shipped $1 does not verify ($file): training one"
    return 1
  fi
}
if [ -x "$BIN/lift-models" ]; then
  use_shipped vlm "$vlm_key" "$vlm" || true
  use_shipped prior "$prior_key" "$prior" || true
fi
# A reward model trained on rollouts of the prior (reward.training.
# prior_episodes > 0) needs the prior first: then they train in turn.
vlm_needs_prior="$("$BIN/lift-vlm" --config "$config" "${sets[@]}" fingerprint --needs-prior)"
missing=()
[ -f "$prior" ] && say "behaviour prior: $prior (cached)" || missing+=(prior)
[ -f "$vlm" ] && say "video-text model: $vlm (cached)" || missing+=(vlm)
declare -A model_out=([vlm]="$vlm" [prior]="$prior")
declare -A model_what=([vlm]="the video-text reward model" [prior]="the behaviour prior")
parallel=0
if [ ${#missing[@]} -eq 2 ] && [ $((2 * threads)) -le "$cores" ] && [ "$vlm_needs_prior" = 0 ]; then parallel=1; fi
training_pids=()
start_training() {  # start_training NAME: lift-NAME train in the background, its log followed
  local m="$1" log="$run_dir/logs/$1-train.log"
  say "training ${model_what[$m]} (once; cached as ${model_out[$m]}; log $log)"
  local extra=()
  [ "$m" = vlm ] && extra=(--prior "$prior")  # read only with reward.training.prior_episodes > 0
  "$BIN/lift-$m" --config "$config" "${sets[@]}" train --out "${model_out[$m]}.partial" "${extra[@]}" >"$log" 2>&1 &
  training_pids+=($!)
  # Its lines on the terminal, prefixed; tail ends by itself with the training.
  tail -n +1 -F --pid="$!" "$log" 2>/dev/null | sed -u "s/^/[$m] /" >&2 &
}
finish_training() {  # finish_training INDEX: waits for missing[INDEX], then moves its model in place
  local m="${missing[$1]}"
  wait "${training_pids[$1]}" || {
    kill "${training_pids[@]}" 2>/dev/null  # the other one, when side by side
    die "lift-$m train failed (log: $run_dir/logs/$m-train.log)"
  }
  mv "${model_out[$m]}.partial" "${model_out[$m]}"
}
# Background jobs of a script ignore Ctrl-C: stop the trainings explicitly.
trap 'kill "${training_pids[@]}" 2>/dev/null; say "interrupted"; exit 130' INT TERM
for idx in "${!missing[@]}"; do
  start_training "${missing[$idx]}"
  [ "$parallel" -eq 1 ] || finish_training "$idx"
done
if [ "$parallel" -eq 1 ]; then
  for idx in "${!missing[@]}"; do finish_training "$idx"; done
fi
wait  # the log followers
trap - INT TERM
sets+=(--set "reward.model_path=$vlm" --set "learner.prior_path=$prior")
if [ "$models_only" -eq 1 ]; then
  say "models ready: $vlm $prior"
  exit 0
fi

# --- zero-shot evaluation at the end -------------------------------------------
# The trained policy and the prior alone on the 8 target tasks with the
# human instructions (eval.episodes each, world seeds never trained on):
# the "did it learn?" table. Skipped when lift-eval was not built.
evaluate_run() {
  [ "$eval_at_end" -eq 1 ] || return 0
  [ -x "$BIN/lift-eval" ] || { say "lift-eval not built: no evaluation"; return 0; }
  local latest="$run_dir/checkpoints/latest"
  [ -f "$latest" ] || { say "no checkpoint in $run_dir/checkpoints: no evaluation"; return 0; }
  local ckpt
  ckpt="$run_dir/checkpoints/$(tr -d '[:space:]' < "$latest")"
  say "evaluating $ckpt and the prior alone zero-shot on the 8 target tasks (log: $run_dir/logs/eval.log)"
  "$BIN/lift-eval" --config "$config" "${sets[@]}" --policy prior --checkpoint "$prior" \
    --method prior --out "$run_dir/eval/prior" >"$run_dir/eval-prior.md" 2>>"$run_dir/logs/eval.log" ||
    die "lift-eval of the prior failed (log: $run_dir/logs/eval.log)"
  "$BIN/lift-eval" --config "$config" "${sets[@]}" --checkpoint "$ckpt" --method "$run_id" \
    --out "$run_dir/eval/trained" >"$run_dir/eval-trained.md" 2>>"$run_dir/logs/eval.log" ||
    die "lift-eval of $ckpt failed (log: $run_dir/logs/eval.log)"
  cat "$run_dir/eval-prior.md" "$run_dir/eval-trained.md"
  # The verdict, plainly: the trained policy against the prior on the same
  # evaluation seeds, with binomial standard errors.
  "$BIN/lift-eval" compare --baseline "$run_dir/eval/prior" --candidate "$run_dir/eval/trained" \
    >"$run_dir/eval-compare.md" 2>>"$run_dir/logs/eval.log" && cat "$run_dir/eval-compare.md"
  grep -h "learning:" "$run_dir/logs/learner-0.log" 2>/dev/null | tail -1 | sed -E 's/^.*(learning:)/\1/' || true
  say "evaluation: $run_dir/eval/{prior,trained}/summary.md (+ CSV), verdict $run_dir/eval-compare.md"
}

# --- launch -----------------------------------------------------------------
say "run '$run_id': $actors actors, $shards reward servers, logs in $run_dir/logs, metrics in $run_dir/metrics"
progress_filter='iteration [0-9]+/|checkpoint|resumed|error|critical|segments:|learning:'

if [ -x "$ROOT/deploy/scripts/launch.sh" ]; then
  # The launch engineer's supervisor: starts every process, restarts what
  # crashes (the learner with --resume), --wait stays until the learner is
  # done and then stops the rest; Ctrl-C stops everything.
  : >>"$run_dir/logs/learner-0.log"
  tail -n 0 -F "$run_dir/logs/learner-0.log" 2>/dev/null | grep --line-buffered -E "$progress_filter" &
  tail_pid=$!
  trap 'kill $tail_pid 2>/dev/null || true' EXIT
  launch_sets=()
  for ((i = 0; i < ${#sets[@]}; i += 2)); do launch_sets+=(--set "${sets[i+1]}"); done
  rc=0
  "$ROOT/deploy/scripts/launch.sh" --config "$config" --actors "$actors" --reward-servers "$shards" \
    --run-id "$run_id" --wait $resume "${security[@]}" "${launch_sets[@]}" || rc=$?
  kill "$tail_pid" 2>/dev/null || true
  [ "$rc" -eq 0 ] || die "the run ended with code $rc: see $run_dir/logs/" "$rc"
  say "training finished: metrics $run_dir/metrics/learner.csv (TensorBoard: tensorboard --logdir $run_dir/metrics), checkpoints $run_dir/checkpoints"
  evaluate_run
  exit 0
fi

# No launcher: start the processes here, stop them all on exit or Ctrl-C.
[ ${#security[@]} -eq 0 ] || die "--security needs deploy/scripts/launch.sh" 2
pids=()
names=()
cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  if [ ${#pids[@]} -gt 0 ]; then
    say "stopping ${#pids[@]} processes"
    for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
    for _ in $(seq 1 100); do
      local alive=0
      for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
      [ $alive -eq 0 ] && break
      sleep 0.1
    done
    for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
  fi
  exit $rc
}
trap cleanup EXIT
trap 'say "interrupted"; exit 130' INT TERM

start() {  # start NAME BINARY ARGS...
  local name="$1"; shift
  "$@" >"$run_dir/logs/$name.log" 2>&1 &
  pids+=($!)
  names+=("$name")
}
start proposer "$BIN/lift-proposer" --config "$config" "${sets[@]}"
for k in $(seq 0 $((shards - 1))); do
  start "reward$k" "$BIN/lift-reward" --config "$config" "${sets[@]}" --id "$k"
done
start learner "$BIN/lift-learner" --config "$config" "${sets[@]}" $resume
learner_pid="${pids[-1]}"
for i in $(seq 0 $((actors - 1))); do
  start "actor$i" "$BIN/lift-actor" --config "$config" "${sets[@]}" --id "$i"
done

# Progress lines from the learner while it runs; any other process dying
# stops the run with its log tail.
tail -n +1 -F --pid="$learner_pid" "$run_dir/logs/learner.log" 2>/dev/null \
  | grep --line-buffered -E "$progress_filter" &
tail_pid=$!
while kill -0 "$learner_pid" 2>/dev/null; do
  for idx in "${!pids[@]}"; do
    p="${pids[$idx]}"
    if ! kill -0 "$p" 2>/dev/null && [ "$p" != "$learner_pid" ]; then
      wait "$p" 2>/dev/null && rc=0 || rc=$?
      say "${names[$idx]} exited (code $rc); last lines of its log:"
      tail -n 20 "$run_dir/logs/${names[$idx]}.log" >&2
      kill "$tail_pid" 2>/dev/null || true
      exit 1
    fi
  done
  sleep 1
done
wait "$learner_pid" && learner_rc=0 || learner_rc=$?
kill "$tail_pid" 2>/dev/null || true
[ "$learner_rc" -eq 0 ] || die "the learner failed (code $learner_rc): see $run_dir/logs/learner.log"
say "training finished: metrics $run_dir/metrics/learner.csv (TensorBoard: tensorboard --logdir $run_dir/metrics), checkpoints $run_dir/checkpoints"
evaluate_run
