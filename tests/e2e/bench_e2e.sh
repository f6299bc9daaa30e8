#!/usr/bin/env bash
# End-to-end throughput benchmark (docs/benchmarks.md "End-to-end training"):
# env steps/s of the 5-process system (proposer, reward server, learner, 2
# actors over DDS on loopback) vs the same models in one process with no DDS
# (`lift-learner bench-local`). Both use the config's model sizes with
# random weights (lift-vlm init, learner.random_prior): the cost does not
# depend on the weights. The rate is env steps over wall time of iterations
# 2..N (iteration 1 includes process start and discovery).
#
#   tests/e2e/bench_e2e.sh [CONFIG] [ITERATIONS]     (LIFT_BIN_DIR: binaries)
#
# LIFT_BENCH_SECURITY=DIR: the multi-process run with DDS Security, each
# process with its role's identity from DIR (./deploy/lift config --security
# DIR); LIFT_BENCH_LOCAL=0: skip the single-process comparison;
# LIFT_BENCH_DOMAIN=D: the DDS domain (default: the config's).
set -euo pipefail
case "${1:-}" in -h|--help) sed -n '2,15p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;; esac
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BIN="${LIFT_BIN_DIR:-$ROOT/build/bin}"
CONFIG="${1:-$ROOT/deploy/configs/default.textproto}"
ITERS="${2:-4}"
WORK="$(mktemp -d /tmp/lift_bench_e2e.XXXXXX)"
RUN="bench$$"
# No OPENBLAS_NUM_THREADS here: the binaries set the BLAS threads with
# torch_threads themselves (lift/common/compute_threads.h), as in a real run.
sets=(--set "run_id=$RUN" --set "run_dir=$WORK/run" --set "reward.model_path=$WORK/vlm.pt"
      --set learner.random_prior=true --set "learner.iterations=$ITERS" --set learner.checkpoint_every=0)
[ -z "${LIFT_BENCH_DOMAIN:-}" ] || sets+=(--set "dds.domain=$LIFT_BENCH_DOMAIN")
"$BIN/lift-vlm" --config "$CONFIG" "${sets[@]}" init --out "$WORK/vlm.pt" >/dev/null

# With DDS Security: env CYCLONEDDS_URI=<localhost.xml>,<role's section> per process.
SEC="${LIFT_BENCH_SECURITY:-}"
as() {  # ROLE: the env prefix of that role's process (nothing without security)
  [ -n "$SEC" ] || return 0
  printf '%s\n' env "CYCLONEDDS_URI=$("$ROOT/deploy/scripts/security.sh" --security "$SEC" --uri "$1")" \
    "LIFT_DDS_SECURITY=$(cd "$SEC/$1" && pwd)"
}
mapfile -t env_proposer < <(as proposer)
mapfile -t env_reward < <(as reward)
mapfile -t env_actor < <(as actor)
mapfile -t env_learner < <(as learner)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT
"${env_proposer[@]}" "$BIN/lift-proposer" --config "$CONFIG" "${sets[@]}" >"$WORK/proposer.log" 2>&1 & pids+=($!)
"${env_reward[@]}" "$BIN/lift-reward" --config "$CONFIG" "${sets[@]}" --id 0 >"$WORK/reward.log" 2>&1 & pids+=($!)
"${env_actor[@]}" "$BIN/lift-actor" --config "$CONFIG" "${sets[@]}" --id 0 >"$WORK/actor0.log" 2>&1 & pids+=($!)
"${env_actor[@]}" "$BIN/lift-actor" --config "$CONFIG" "${sets[@]}" --id 1 >"$WORK/actor1.log" 2>&1 & pids+=($!)
"${env_learner[@]}" "$BIN/lift-learner" --config "$CONFIG" "${sets[@]}" >"$WORK/learner.log" 2>&1
cleanup
pids=()

# env steps/s over iterations 2..N: sum(length * count) / sum(iteration seconds).
rate() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) { if ($i == "episode/length") l = i;
                       if ($i == "episode/count") c = i; if ($i == "throughput/iteration_seconds") t = i }; next }
           NR > 2 { steps += $l * $c; secs += $t }
           END { if (secs > 0) printf "%.1f", steps / secs; else print "nan" }' "$1"
}
multi="$(rate "$WORK/run/metrics/learner.csv")"
if [ "${LIFT_BENCH_LOCAL:-1}" = 0 ]; then
  echo "config $CONFIG, $ITERS iterations (rate over iterations 2..$ITERS)${SEC:+, DDS Security $SEC}"
  echo "multi-process env steps/s: $multi"
  echo "logs: $WORK"
  exit 0
fi
"$BIN/lift-learner" --config "$CONFIG" "${sets[@]}" bench-local --reward-model "$WORK/vlm.pt" \
  >"$WORK/local.log" 2>&1
local="$(rate "$WORK/run/bench_local/bench_local.csv")"
echo "config $CONFIG, $ITERS iterations (rate over iterations 2..$ITERS)${SEC:+, DDS Security $SEC}"
echo "multi-process env steps/s: $multi"
echo "single-process (bench-local) env steps/s: $local"
awk -v m="$multi" -v l="$local" 'BEGIN { if (l > 0) printf "ratio: %.2f\n", m / l }'
echo "logs: $WORK"
