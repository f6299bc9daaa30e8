#!/usr/bin/env bash
# Reward-server benchmark (docs/benchmarks.md "## Reward server (lift-reward)").
#   reward_server/tools/bench_reward.sh [BUILD_DIR] [MODEL]
# 1. lift-vlm bench: frame-once batched encoder forward vs naive re-encoding
#    of every window, in one process (the limit the server is compared to).
# 2. lift-reward under load: P publisher processes (4 envs each) push
#    segments of 50 steps + 15 context frames at 64x64 as fast as
#    back-pressure allows; a sink reads every Reward (AllShardsPattern).
set -euo pipefail
case "${1:-}" in -h|--help) sed -n '2,8p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;; esac
BUILD=${1:-build}
MODEL=${2:-}
BIN=$BUILD/bin
PUBLISHERS=${PUBLISHERS:-3}
SEGMENTS=${SEGMENTS:-40}          # per publisher
BATCH=${BATCH:-16}
export OPENBLAS_NUM_THREADS=1
TMP=$(mktemp -d /tmp/lift_reward_bench.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$TMP"' EXIT
RUN="bench$$"
cat > "$TMP/run.textproto" <<CFG
run_id: "$RUN"
run_dir: "$TMP/run"
torch_threads: 1
dds { status_period_s: 1 }
reward { server { max_batch_segments: $BATCH max_wait_ms: 20 queue_segments: 64 } }
CFG
if [[ -z "$MODEL" ]]; then
  MODEL=$TMP/random.vlm
  "$BIN/lift-vlm" --config "$TMP/run.textproto" init --out "$MODEL" --seed 1 >/dev/null
fi
echo "== lift-vlm bench (one process, batches of $BATCH segments)"
"$BIN/lift-vlm" --config "$TMP/run.textproto" bench --model "$MODEL" --segments 32 --steps 50 --batch "$BATCH" --reps 3 \
  ${FRAME_ONCE_ONLY:+--frame-once-only}
echo "== lift-reward under load: $PUBLISHERS publishers x $SEGMENTS segments x 50 steps"
"$BIN/lift-reward" --config "$TMP/run.textproto" --id 0 --model "$MODEL" 2> "$TMP/server.log" &
SERVER=$!
TOTAL=$((PUBLISHERS * SEGMENTS))
"$BIN/lift-reward-load" --config "$TMP/run.textproto" sink --expect "$TOTAL" --timeout 600 > "$TMP/sink.json" &
SINK=$!
sleep 1
PUBS=()
for i in $(seq 0 $((PUBLISHERS - 1))); do
  INS=""
  [[ $i == 0 ]] && INS="kill a zombie"   # one process publishes the Task
  "$BIN/lift-reward-load" --config "$TMP/run.textproto" publish --actor-id "$i" --envs 4 \
    --segments "$SEGMENTS" --steps 50 --instruction "$INS" --task-id bench/0 \
    > "$TMP/pub$i.json" 2> "$TMP/pub$i.log" &
  PUBS+=($!)
done
for p in "${PUBS[@]}"; do wait "$p" || echo "publisher $p failed"; done
wait "$SINK" || echo "sink incomplete"
kill -INT "$SERVER"; wait "$SERVER" || true
cat "$TMP"/pub*.json
cat "$TMP/sink.json"
grep -E "stopped:" "$TMP/server.log" | sed 's/.*stopped:/server stopped:/'
