#!/usr/bin/env bash
# What `./deploy/lift status` runs: the processes of launched runs (alive,
# state, restarts, uptime, last exit code) and the run's progress (the
# learner's last progress line and metrics row).
#
#   ./deploy/lift status [--run-id ID | --run-dir DIR] [--dds] [--events N]
#
#   --dds      also the live DDS view of every process (lift-monitor status:
#              role, incarnation, policy version, lag, queues, rates); a run
#              launched with --security is watched with its monitor identity
#   --events N last N supervisor events (default 5)
#
# Without --run-id/--run-dir: every run launched on this machine. Exit code
# 0 when every supervisor shown is running, 3 when some is not, 2 when no
# run is found.
set -euo pipefail
# shellcheck source=launch.sh
source "$(dirname "${BASH_SOURCE[0]}")/launch.sh"

die() { printf '\033[1;31mlift status: error:\033[0m %s\n' "$1" >&2; exit "${2:-1}"; }

run_id="" run_dir="" dds=0 events=5
while [ $# -gt 0 ]; do
  case "$1" in
    --run-id) run_id="${2:?}"; shift 2 ;;
    --run-dir) run_dir="${2:?}"; shift 2 ;;
    --dds) dds=1; shift ;;
    --events) events="${2:?}"; shift 2 ;;
    -h|--help) sed -n '2,14p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown option '$1'" 2 ;;
  esac
done

dirs=()
if [ -n "$run_dir" ]; then
  for d in "$run_dir"/launch/*/; do [ -f "$d/meta" ] && dirs+=("${d%/}"); done
else
  while IFS= read -r d; do dirs+=("$d"); done < <(registered_launches "$run_id")
fi
[ ${#dirs[@]} -gt 0 ] || die "no launched run found${run_id:+ for run id '$run_id'}${run_dir:+ in '$run_dir'}" 2

duration() {  # SECONDS -> 1h02m03s
  local s="$1"
  if [ "$s" -ge 3600 ]; then printf '%dh%02dm%02ds' $((s / 3600)) $((s % 3600 / 60)) $((s % 60))
  elif [ "$s" -ge 60 ]; then printf '%dm%02ds' $((s / 60)) $((s % 60))
  else printf '%ds' "$s"; fi
}

rc=0
t_now="$(date +%s)"
for d in "${dirs[@]}"; do
  instance="$(kv "$d/meta" instance)" rid="$(kv "$d/meta" run_id)" rdir="$(kv "$d/meta" run_dir)"
  started="$(kv "$d/meta" started_at)"
  if supervisor_alive "$d"; then
    sup="supervisor $(cat "$d/supervisor.pid") running, up $(duration $((t_now - started)))"
  else
    sup="supervisor not running ($(cat "$d/state" 2>/dev/null || echo 'never started'))"
    rc=3
  fi
  echo "run $rid  instance $instance  $sup"
  echo "  run dir $rdir   config $(kv "$d/meta" config)"
  {
    echo "NAME PID ALIVE STATE RESTARTS UPTIME LAST-EXIT LOG"
    for f in "$d"/procs/*; do
      [ -f "$f" ] || continue
      n="$(kv "$f" name)" p="$(kv "$f" pid)" st="$(kv "$f" state)"
      alive=no
      pid_is "$p" "${n%%-*}" && alive=yes
      up=-
      if [ "$alive" = yes ]; then up="$(duration $((t_now - $(kv "$f" started_at))))"; fi
      le="$(kv "$f" last_exit)"
      echo "$n $p $alive $st $(kv "$f" restarts) $up ${le:--} $(kv "$f" log)"
    done
  } | column -t | sed 's/^/  /'
  # Progress: the learner's last progress line and metrics row.
  log="$rdir/logs/learner-0.log"
  if [ -f "$log" ]; then
    line="$(grep -E "iteration [0-9]+|resumed|checkpoint" "$log" | tail -1 || true)"
    [ -n "$line" ] && echo "  learner: $line"
  fi
  csv="$rdir/metrics/learner.csv"
  if [ -f "$csv" ] && [ "$(wc -l <"$csv")" -ge 2 ]; then
    echo "  metrics ($csv, $(( $(wc -l <"$csv") - 1 )) rows), last row:"
    paste -d= <(head -1 "$csv" | tr ',' '\n') <(tail -1 "$csv" | tr ',' '\n') | awk 'NR <= 16' \
      | paste -sd' ' | fold -s -w 110 | sed 's/^/    /'
  fi
  if [ "$events" -gt 0 ] && [ -f "$d/supervisor.log" ]; then
    echo "  last supervisor events ($d/supervisor.log):"
    tail -n "$events" "$d/supervisor.log" | sed 's/^/    /'
  fi
  if [ "$dds" -eq 1 ]; then
    mon="${LIFT_BUILD:-$LIFT_ROOT/build}/bin/lift-monitor"
    if [ -x "$mon" ]; then
      echo "  DDS (lift-monitor status --run-id $rid):"
      eval "mon_sets=($(kv "$d/meta" sets))"
      # A secure run (launch --security): the monitor's identity.
      sec="$(kv "$d/meta" security)" mon_env=() mon_s=3
      if [ -n "$sec" ]; then
        mon_s=12  # the security handshake with every process comes first
        mon_env=(env "CYCLONEDDS_URI=$(kv "$d/meta" security_base),file://$sec/monitor/cyclonedds.xml"
                 "LIFT_DDS_SECURITY=$sec/monitor")
      fi
      "${mon_env[@]}" "$mon" --config "$(kv "$d/meta" config)" "${mon_sets[@]}" --run-id "$rid" --duration "$mon_s" status 2>&1 \
        | sed 's/^/    /' || true
    else
      echo "  (--dds: $mon is not built)"
    fi
  fi
done
exit "$rc"
