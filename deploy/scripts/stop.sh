#!/usr/bin/env bash
# What `./deploy/lift stop` runs: ends the processes of launched runs
# cleanly. The supervisor gets SIGTERM and stops its children (SIGTERM, then
# SIGKILL after its --stop-timeout); processes left behind by a supervisor
# that died are ended here the same way.
#
#   ./deploy/lift stop [--run-id ID | --run-dir DIR | --all] [--timeout S]
#
# Without an argument: the one run launched on this machine (an error if
# there are several). Exit codes: 0 all stopped, 1 something survived,
# 2 bad arguments or nothing to stop.
set -euo pipefail
# shellcheck source=launch.sh
source "$(dirname "${BASH_SOURCE[0]}")/launch.sh"

say() { printf '\033[1mlift stop:\033[0m %s\n' "$*" >&2; }
die() { printf '\033[1;31mlift stop: error:\033[0m %s\n' "$1" >&2; exit "${2:-1}"; }

run_id="" run_dir="" all=0 timeout=20
while [ $# -gt 0 ]; do
  case "$1" in
    --run-id) run_id="${2:?}"; shift 2 ;;
    --run-dir) run_dir="${2:?}"; shift 2 ;;
    --all) all=1; shift ;;
    --timeout) timeout="${2:?}"; shift 2 ;;
    -h|--help) sed -n '2,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown option '$1'" 2 ;;
  esac
done

dirs=()
if [ -n "$run_dir" ]; then
  for d in "$run_dir"/launch/*/; do [ -f "$d/meta" ] && dirs+=("${d%/}"); done
elif [ -n "$run_id" ]; then
  while IFS= read -r d; do dirs+=("$d"); done < <(registered_launches "$run_id")
else
  while IFS= read -r d; do
    supervisor_alive "$d" && dirs+=("$d")
  done < <(registered_launches)
  if [ "$all" -eq 0 ] && [ ${#dirs[@]} -gt 0 ]; then
    runs="$(for d in "${dirs[@]}"; do kv "$d/meta" run_id; done | sort -u)"
    if [ "$(echo "$runs" | wc -l)" -gt 1 ]; then
      die "several runs are launched here ($(echo "$runs" | tr '\n' ' ')): name one with --run-id, or --all" 2
    fi
  fi
fi
[ ${#dirs[@]} -gt 0 ] || die "no launched run found${run_id:+ for run id '$run_id'}${run_dir:+ in '$run_dir'}" 2

failed=0
for d in "${dirs[@]}"; do
  instance="$(kv "$d/meta" instance)"
  if supervisor_alive "$d"; then
    spid="$(cat "$d/supervisor.pid")"
    say "$instance: stopping (supervisor $spid)"
    kill -TERM "$spid" 2>/dev/null || true
    for _ in $(seq 1 $((timeout * 10))); do
      pid_is "$spid" launch.sh || break
      sleep 0.1
    done
    if pid_is "$spid" launch.sh; then
      say "$instance: the supervisor did not finish within ${timeout}s: SIGKILL"
      kill -KILL "$spid" 2>/dev/null || true
    fi
  fi
  # Anything still alive (supervisor killed or crashed): TERM, wait, KILL.
  left=()
  for f in "$d"/procs/*; do
    [ -f "$f" ] || continue
    p="$(kv "$f" pid)" n="$(kv "$f" name)"
    if pid_is "$p" "${n%%-*}"; then
      kill -TERM "$p" 2>/dev/null || true
      left+=("$p:$n")
    fi
  done
  if [ ${#left[@]} -gt 0 ]; then
    say "$instance: ending ${#left[@]} processes the supervisor left: ${left[*]}"
    for _ in $(seq 1 $((timeout * 10))); do
      any=0
      for e in "${left[@]}"; do pid_is "${e%%:*}" "$(echo "${e#*:}" | cut -d- -f1)" && any=1; done
      [ "$any" -eq 0 ] && break
      sleep 0.1
    done
    for e in "${left[@]}"; do
      if pid_is "${e%%:*}" "$(echo "${e#*:}" | cut -d- -f1)"; then
        say "$instance: ${e#*:} (pid ${e%%:*}) ignores SIGTERM: SIGKILL"
        kill -KILL "${e%%:*}" 2>/dev/null || true
      fi
    done
  fi
  sleep 0.2
  for f in "$d"/procs/*; do
    [ -f "$f" ] || continue
    p="$(kv "$f" pid)" n="$(kv "$f" name)"
    if pid_is "$p" "${n%%-*}"; then
      say "$instance: $n (pid $p) is still alive"
      failed=1
    fi
  done
  [ "$failed" -eq 0 ] && rm -f "$STATE_DIR/launches/$instance.launch"
  say "$instance: stopped ($(cat "$d/state" 2>/dev/null || echo 'no state'))"
done
exit "$failed"
