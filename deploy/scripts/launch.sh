#!/usr/bin/env bash
# What `./deploy/lift launch` runs: starts the processes of a run under a
# supervisor (one per launch, in bash) that restarts what crashes.
#
#   ./deploy/lift launch --config FILE [--actors N] [--reward-servers M] [--run-id ID]
#                        [--role all|ROLE[,ROLE...]] [--first-id K] [--set k=v ...]
#                        [--wait] [--resume] [--max-restarts N] [--stop-timeout S]
#                        [--bin-dir DIR] [--security DIR [--identity ROLE=NAME ...]]
#
#   --role all (default)  proposer, M reward servers (--id 0..M-1), the learner
#                         and N actors (--id 0..N-1) on this machine; --actors
#                         and --reward-servers set num_actors / reward_shards.
#   --role actor          only actors: --actors N of them with ids K..K+N-1
#                         (--first-id K, default 0) for an extra machine; they
#                         join the run by DDS discovery (no shared files).
#   --role learner,proposer,reward   the head of a multi-host run.
#   --wait                stay in the foreground until the learner finishes
#                         (then stop the rest); Ctrl-C stops everything.
#   --resume              start the learner with --resume.
#   --set k=v             passed to every process (e.g. dds.cyclone_config=F).
#   --security DIR        DDS Security (./deploy/lift config --security DIR):
#                         every process gets its own CYCLONEDDS_URI, the base
#                         config (dds.cyclone_config, else $CYCLONEDDS_URI,
#                         else deploy/cyclonedds/localhost.xml) followed by
#                         DIR/<role>/cyclonedds.xml, and LIFT_DDS_SECURITY=
#                         DIR/<role> (default: $LIFT_DDS_SECURITY_DIR).
#   --identity ROLE=NAME  use identity DIR/NAME for ROLE (e.g. actor=actor-h7,
#                         made with config --security --identity actor-h7:actor)
#
# Logs: <run_dir>/logs/<role>-<id>.log (appended across restarts). State:
# <run_dir>/launch/<instance>/ (supervisor.pid, supervisor.log, procs/*),
# registered under $LIFT_STATE_DIR (default ~/.local/state/lift) so that
# `./deploy/lift stop|status` find it. Exit codes: 0 ok (with --wait: the
# learner finished), 1 failure, 2 bad arguments or config, 130 interrupted.
#
# Supervision: a process that exits non-zero (or by a signal) is restarted
# after 1, 2, 4, ... 30 s (reset after 60 s of uptime), at most
# --max-restarts times in a row; the learner is restarted with --resume.
# Exit code 2 (bad config) is never retried: the run stops. An actor, reward
# server or proposer that exits 0 is left stopped; the learner exiting 0
# ends the run.
set -euo pipefail

ROOT="${LIFT_ROOT:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}"
BUILD="${LIFT_BUILD:-$ROOT/build}"
STATE_DIR="${LIFT_STATE_DIR:-${XDG_STATE_HOME:-$HOME/.local/state}/lift}"

say() { printf '\033[1mlift launch:\033[0m %s\n' "$*" >&2; }
die() { printf '\033[1;31mlift launch: error:\033[0m %s\n' "$1" >&2; exit "${2:-1}"; }
now() { echo "$EPOCHSECONDS"; }  # bash builtin: no fork in the supervisor loop
utc() { TZ=UTC printf '%(%Y-%m-%dT%H:%M:%SZ)T' -1; }

# ---------------------------------------------------------------------------
# Shared with stop.sh and status.sh (they source this file).

# Prints the launch directories registered for a run id (or all).
registered_launches() {  # [RUN_ID]
  local f
  [ -d "$STATE_DIR/launches" ] || return 0
  for f in "$STATE_DIR"/launches/*.launch; do
    [ -f "$f" ] || continue
    local dir run
    dir="$(sed -n 's/^launch_dir=//p' "$f")"
    run="$(sed -n 's/^run_id=//p' "$f")"
    if [ -z "${1:-}" ] || [ "$run" = "$1" ]; then
      [ -d "$dir" ] && echo "$dir"
    fi
  done
}

# True when the pid is alive and runs the expected executable (guards
# against pid reuse after a reboot or a long time).
pid_is() {  # PID EXE_SUBSTRING
  local pid="$1" want="$2" cmd
  [ -n "$pid" ] && [ "$pid" -gt 0 ] 2>/dev/null || return 1
  [ -r "/proc/$pid/cmdline" ] || return 1
  cmd="$(tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null || true)"
  [ -n "$cmd" ] || return 1  # zombie
  [[ "$cmd" == *"$want"* ]]
}

supervisor_alive() {  # LAUNCH_DIR
  local pid
  pid="$(cat "$1/supervisor.pid" 2>/dev/null || true)"
  pid_is "$pid" "launch.sh"
}

kv() {  # FILE KEY
  sed -n "/^$2=/{s/^$2=//;p;q}" "$1" 2>/dev/null
}

[[ "${BASH_SOURCE[0]}" != "$0" ]] && return 0

# ---------------------------------------------------------------------------
# Arguments.

usage() { sed -n '2,41p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }

orig_args=("$@")
config="" actors="" shards="" run_id="" roles="all" first_id=0 wait_mode=0 resume=0
max_restarts=10 stop_timeout=15 bin_dir="${LIFT_BIN_DIR:-$BUILD/bin}" supervisor_mode=0
user_sets=()
security_dir="${LIFT_DDS_SECURITY_DIR:-}"
declare -A identity=([learner]=learner [reward]=reward [proposer]=proposer [actor]=actor)
while [ $# -gt 0 ]; do
  case "$1" in
    --config) config="${2:?--config needs a file}"; shift 2 ;;
    --actors) actors="${2:?}"; shift 2 ;;
    --reward-servers) shards="${2:?}"; shift 2 ;;
    --run-id) run_id="${2:?}"; shift 2 ;;
    --role) roles="${2:?}"; shift 2 ;;
    --first-id) first_id="${2:?}"; shift 2 ;;
    --set) user_sets+=(--set "${2:?}"); shift 2 ;;
    --wait) wait_mode=1; shift ;;
    --resume) resume=1; shift ;;
    --max-restarts) max_restarts="${2:?}"; shift 2 ;;
    --stop-timeout) stop_timeout="${2:?}"; shift 2 ;;
    --bin-dir) bin_dir="${2:?}"; shift 2 ;;
    --security) security_dir="${2:?--security needs a directory}"; shift 2 ;;
    --identity)
      [[ "${2:-}" =~ ^(learner|reward|proposer|actor)=([A-Za-z0-9_-]{1,48})$ ]] \
        || die "--identity '${2:-}': use ROLE=NAME (roles learner, reward, proposer, actor)" 2
      identity[${BASH_REMATCH[1]}]="${BASH_REMATCH[2]}"; shift 2 ;;
    --__supervisor) supervisor_mode=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) usage >&2; die "unknown option '$1'" 2 ;;
  esac
done
[ -n "$config" ] || die "--config FILE is required (e.g. deploy/configs/tiny.textproto)" 2
[ -f "$config" ] || die "config '$config' not found" 2
config="$(cd "$(dirname "$config")" && pwd)/$(basename "$config")"
for n in "$first_id" "$max_restarts" "$stop_timeout" ${actors:+"$actors"} ${shards:+"$shards"}; do
  [[ "$n" =~ ^[0-9]+$ ]] || die "'$n' is not a non-negative integer" 2
done
[ -z "$run_id" ] || [[ "$run_id" =~ ^[A-Za-z0-9_-]{1,48}$ ]] \
  || die "run id '$run_id' must match [A-Za-z0-9_-]{1,48}" 2

want_role() { [ "$roles" = "all" ] || [[ ",$roles," == *",$1,"* ]]; }
for r in ${roles//,/ }; do
  case "$r" in all|actor|reward|learner|proposer) ;; *) die "unknown role '$r'" 2 ;; esac
done

# ---------------------------------------------------------------------------
# The resolved config (defaults, file, --set), read with `lift-monitor
# config` when it is built, else from the file's top-level fields (an extra
# actor host may have only lift-actor).

sets=("${user_sets[@]}")
[ -n "$run_id" ] && sets+=(--set "run_id=$run_id")
if [ "$roles" = "all" ]; then
  [ -n "$actors" ] && sets+=(--set "num_actors=$actors")
  [ -n "$shards" ] && sets+=(--set "reward_shards=$shards")
fi

monitor_bin=""
for d in "$BUILD/bin" "$bin_dir"; do
  [ -x "$d/lift-monitor" ] && { monitor_bin="$d/lift-monitor"; break; }
done

resolve() {  # FIELD...: one value per line
  if [ -n "$monitor_bin" ]; then
    "$monitor_bin" config "$@" --config "$config" "${sets[@]}"
    return
  fi
  local f v i
  for f in "$@"; do
    v=""
    for ((i = 0; i < ${#sets[@]}; i += 2)); do
      [[ "${sets[i+1]}" == "$f="* ]] && v="${sets[i+1]#*=}"
    done
    if [ -z "$v" ]; then
      v="$(grep -m1 -E "^$f:" "$config" | sed -E "s/^$f:[[:space:]]*//; s/[[:space:]]*#.*$//; s/^\"(.*)\"$/\1/")"
    fi
    if [ -z "$v" ]; then
      case "$f" in run_id) v=lift ;; run_dir) v=runs/lift ;; num_actors) v=2 ;; reward_shards) v=1 ;; esac
    fi
    echo "$v"
  done
}

if ! resolved="$(resolve run_id run_dir num_actors reward_shards dds.cyclone_config 2>&1)"; then
  die "bad config: $resolved" 2
fi
{ read -r cfg_run_id; read -r cfg_run_dir; read -r cfg_actors; read -r cfg_shards; read -r cfg_cyclone || true; } <<<"$resolved"

# DDS Security: each role's CYCLONEDDS_URI is the base config and then its
# identity's security section (Cyclone merges a comma-separated list).
declare -A role_env=()
if [ -n "$security_dir" ]; then
  [ -d "$security_dir" ] || die "security directory '$security_dir' not found (make it: ./deploy/lift config --security DIR)" 2
  security_dir="$(cd "$security_dir" && pwd)"
  if [ -n "$cfg_cyclone" ]; then
    [ -f "$cfg_cyclone" ] || die "dds.cyclone_config '$cfg_cyclone' not found" 2
    base_uri="file://$(cd "$(dirname "$cfg_cyclone")" && pwd)/$(basename "$cfg_cyclone")"
    # The processes must read CYCLONEDDS_URI, not the file alone.
    sets+=(--set 'dds.cyclone_config=""')
  elif [ -n "${CYCLONEDDS_URI:-}" ]; then
    base_uri="$CYCLONEDDS_URI"
  else
    base_uri="file://$ROOT/deploy/cyclonedds/localhost.xml"
  fi
  for r in learner reward proposer actor; do
    want_role "$r" || continue
    d="$security_dir/${identity[$r]}"
    for f in cyclonedds.xml ca.pem cert.pem key.pem crl.pem governance.p7s permissions.p7s; do
      [ -r "$d/$f" ] || die "$d/$f is missing or unreadable (identity '${identity[$r]}' for role $r)" 2
    done
    [ "$(cat "$d/role.txt" 2>/dev/null)" = "$r" ] || die "identity '${identity[$r]}' is not a $r (its $d/role.txt)" 2
    [[ "$d" != *,* ]] || die "the security directory must not contain ',' (CYCLONEDDS_URI is a comma-separated list)" 2
    printf -v q '%q ' env "CYCLONEDDS_URI=$base_uri,file://$d/cyclonedds.xml" "LIFT_DDS_SECURITY=$d"
    role_env[$r]="$q"
  done
fi
# A new run id gets its own run directory next to the configured one,
# unless --set run_dir=... says otherwise.
user_run_dir=0
for s in "${user_sets[@]}"; do [[ "$s" == run_dir=* ]] && user_run_dir=1; done
if [ -n "$run_id" ] && [ "$user_run_dir" -eq 0 ]; then
  cfg_run_dir="$(dirname "$cfg_run_dir")/$run_id"
  sets+=(--set "run_dir=$cfg_run_dir")
fi
run_id="$cfg_run_id"
mkdir -p "$cfg_run_dir/logs"
run_dir="$(cd "$cfg_run_dir" && pwd)"

# The processes of this launch: name, role, command.
names=() proc_roles=() cmds=()
add_proc() {  # NAME ROLE BINARY ARGS...
  local name="$1" role="$2" q
  shift 2
  printf -v q '%q ' "$@"
  names+=("$name") proc_roles+=("$role") cmds+=("${role_env[$role]:-}$q")
}
if want_role proposer; then
  add_proc proposer-0 proposer "$bin_dir/lift-proposer" --config "$config" "${sets[@]}"
fi
if want_role reward; then
  for ((k = 0; k < cfg_shards; k++)); do
    add_proc "reward-$k" reward "$bin_dir/lift-reward" --config "$config" "${sets[@]}" --id "$k"
  done
fi
if want_role learner; then
  learner_args=(--config "$config" "${sets[@]}")
  [ "$resume" -eq 1 ] && learner_args+=(--resume)
  add_proc learner-0 learner "$bin_dir/lift-learner" "${learner_args[@]}"
fi
if want_role actor; then
  if [ "$roles" = "all" ]; then
    n_local="$cfg_actors"
  else
    n_local="${actors:-$cfg_actors}"
  fi
  for ((i = first_id; i < first_id + n_local; i++)); do
    add_proc "actor-$i" actor "$bin_dir/lift-actor" --config "$config" "${sets[@]}" --id "$i"
  done
fi
[ ${#names[@]} -gt 0 ] || die "nothing to launch (roles '$roles', --actors ${actors:-?})" 2
for c in "${cmds[@]}"; do
  eval "words=($c)"
  b="${words[0]}"
  [ "$b" != env ] || b="$(printf '%s\n' "${words[@]}" | grep -m1 -v -e '^env$' -e '=')"
  [ -x "$b" ] || die "$b is missing (build it: ./deploy/lift setup, or pass --bin-dir)"
done

if [ "$roles" = "all" ]; then
  instance="$run_id"
else
  instance="$run_id.${roles//,/+}-$first_id"
fi
launch_dir="$run_dir/launch/$instance"
procs_dir="$launch_dir/procs"

# ---------------------------------------------------------------------------
# The supervisor.

log_event() {  # MESSAGE
  local line
  line="$(utc) $*"
  echo "$line" >>"$launch_dir/supervisor.log"
  [ "$wait_mode" -eq 1 ] && printf '\033[1mlift launch:\033[0m %s\n' "$*" >&2
  return 0
}

declare -a pid restarts failures started state last_exit next_start
write_state() {  # INDEX
  local i="$1" tmp="$procs_dir/.${names[$1]}.tmp"
  {
    echo "name=${names[i]}"
    echo "role=${proc_roles[i]}"
    echo "pid=${pid[i]}"
    echo "state=${state[i]}"
    echo "restarts=${restarts[i]}"
    echo "started_at=${started[i]}"
    echo "last_exit=${last_exit[i]}"
    echo "log=$run_dir/logs/${names[i]}.log"
  } >"$tmp"
  mv -f "$tmp" "$procs_dir/${names[i]}"
}

start_proc() {  # INDEX
  local i="$1" cmd="${cmds[$1]}" log="$run_dir/logs/${names[$1]}.log"
  # A restarted learner resumes from its last checkpoint.
  if [ "${proc_roles[i]}" = learner ] && [ "${restarts[i]}" -gt 0 ] && [[ "$cmd" != *" --resume "* ]]; then
    cmd+="--resume "
  fi
  echo "=== lift launch $(utc): starting ${names[i]} (start $((restarts[i] + 1))): $cmd" >>"$log"
  # Own session: a terminal's Ctrl-C reaches only the supervisor, which
  # stops the children in order.
  ( eval "exec setsid $cmd" ) >>"$log" 2>&1 </dev/null &
  pid[i]=$!
  started[i]=$EPOCHSECONDS
  state[i]=running
  write_state "$i"
  log_event "started ${names[i]} pid ${pid[i]}$([ "${restarts[i]}" -gt 0 ] && echo " (restart ${restarts[i]})")"
}

stopping=0
stop_reason=""
on_signal() { stopping=1; stop_reason="$1"; }

shutdown_all() {  # stop every live child: TERM, wait, KILL
  local i alive deadline
  for i in "${!names[@]}"; do
    if [ "${state[i]}" = running ] && kill -0 "${pid[i]}" 2>/dev/null; then
      kill -TERM "${pid[i]}" 2>/dev/null || true
      state[i]=stopping
      write_state "$i"
    elif [ "${state[i]}" = backoff ]; then
      state[i]=stopped
      write_state "$i"
    fi
  done
  deadline=$(( EPOCHSECONDS + stop_timeout ))
  while :; do
    alive=0
    for i in "${!names[@]}"; do
      [ "${state[i]}" = stopping ] || continue
      if kill -0 "${pid[i]}" 2>/dev/null && pid_is "${pid[i]}" "${names[i]%%-*}"; then
        alive=1
      else
        wait "${pid[i]}" 2>/dev/null && last_exit[i]=0 || last_exit[i]=$?
        state[i]=stopped
        write_state "$i"
        log_event "${names[i]} stopped (exit ${last_exit[i]})"
      fi
    done
    [ "$alive" -eq 0 ] && break
    if [ "$EPOCHSECONDS" -ge "$deadline" ]; then
      for i in "${!names[@]}"; do
        if [ "${state[i]}" = stopping ]; then
          log_event "${names[i]} did not stop within ${stop_timeout}s: SIGKILL"
          kill -KILL "${pid[i]}" 2>/dev/null || true
          wait "${pid[i]}" 2>/dev/null || true
          last_exit[i]=137
          state[i]=killed
          write_state "$i"
        fi
      done
      break
    fi
    sleep 0.1
  done
}

supervise() {
  mkdir -p "$procs_dir"
  rm -f "$procs_dir"/* 2>/dev/null || true
  echo $$ >"$launch_dir/supervisor.pid"
  {
    echo "run_id=$run_id"
    echo "instance=$instance"
    echo "roles=$roles"
    echo "config=$config"
    echo "run_dir=$run_dir"
    echo "started_at=$(now)"
    echo "supervisor_pid=$$"
    printf 'sets=%s\n' "$(printf '%q ' "${sets[@]}")"
    echo "security=$security_dir"
    echo "security_base=${base_uri:-}"
  } >"$launch_dir/meta"
  mkdir -p "$STATE_DIR/launches"
  printf 'run_id=%s\nlaunch_dir=%s\n' "$run_id" "$launch_dir" >"$STATE_DIR/launches/$instance.launch"
  trap 'on_signal SIGINT' INT
  trap 'on_signal SIGTERM' TERM
  trap 'on_signal SIGHUP' HUP
  log_event "supervisor $$: run $run_id, ${#names[@]} processes (${names[*]}), config $config"
  local i
  for i in "${!names[@]}"; do
    restarts[i]=0 failures[i]=0 last_exit[i]="" next_start[i]=0
    start_proc "$i"
  done
  echo "running" >"$launch_dir/state"

  local result=0 rc uptime delay
  while [ "$stopping" -eq 0 ]; do
    for i in "${!names[@]}"; do
      [ "$stopping" -eq 0 ] || break
      case "${state[i]}" in
        running)
          kill -0 "${pid[i]}" 2>/dev/null && continue
          wait "${pid[i]}" 2>/dev/null && rc=0 || rc=$?
          [ "$stopping" -eq 0 ] || break  # a signal came in meanwhile
          last_exit[i]=$rc
          uptime=$(( EPOCHSECONDS - started[i] ))
          if [ "$rc" -eq 0 ]; then
            state[i]=exited
            write_state "$i"
            log_event "${names[i]} exited 0 after ${uptime}s"
            if [ "${proc_roles[i]}" = learner ]; then
              stopping=1 stop_reason="the learner finished"
            fi
          elif [ "$rc" -eq 2 ]; then
            state[i]=failed
            write_state "$i"
            log_event "${names[i]} exited 2 (bad config or arguments): not restarting; stopping the run. See $run_dir/logs/${names[i]}.log"
            stopping=1 stop_reason="${names[i]} rejected its config" result=2
          else
            [ "$uptime" -ge 60 ] && failures[i]=0
            failures[i]=$((failures[i] + 1))
            if [ "${failures[i]}" -gt "$max_restarts" ]; then
              state[i]=failed
              write_state "$i"
              log_event "${names[i]} crashed (exit $rc) ${failures[i]} times in a row: giving up"
              if [ "${proc_roles[i]}" = learner ]; then
                stopping=1 stop_reason="the learner keeps crashing" result=1
              fi
              continue
            fi
            delay=$(( 1 << (failures[i] - 1) ))
            [ "$delay" -gt 30 ] && delay=30
            state[i]=backoff
            next_start[i]=$(( EPOCHSECONDS + delay ))
            write_state "$i"
            log_event "${names[i]} crashed (exit $rc after ${uptime}s): restarting in ${delay}s$([ "${proc_roles[i]}" = learner ] && echo ' with --resume')"
          fi
          ;;
        backoff)
          if [ "$EPOCHSECONDS" -ge "${next_start[i]}" ]; then
            restarts[i]=$((restarts[i] + 1))
            start_proc "$i"
          fi
          ;;
      esac
    done
    # Nothing left to supervise (e.g. actors only, all exited 0).
    local live=0
    for i in "${!names[@]}"; do
      case "${state[i]}" in running|backoff) live=1 ;; esac
    done
    if [ "$live" -eq 0 ] && [ "$stopping" -eq 0 ]; then
      stopping=1 stop_reason="no process left to supervise"
      for i in "${!names[@]}"; do [ "${state[i]}" = failed ] && result=1; done
    fi
    # Interruptible wait: a trapped signal ends it at once.
    sleep 0.2 & wait $! 2>/dev/null || true
  done
  [ "$stop_reason" = SIGINT ] && result=130
  log_event "stopping ($stop_reason)"
  echo "stopping" >"$launch_dir/state"
  shutdown_all
  echo "finished $result $(now) $stop_reason" >"$launch_dir/state"
  log_event "supervisor $$ done (exit $result)"
  rm -f "$launch_dir/supervisor.pid"
  return "$result"
}

if [ "$supervisor_mode" -eq 1 ]; then
  supervise
  exit $?
fi

mkdir -p "$launch_dir"
if supervisor_alive "$launch_dir"; then
  die "run '$run_id' ($instance) is already launched (supervisor $(cat "$launch_dir/supervisor.pid")); ./deploy/lift stop --run-id $run_id first" 1
fi

print_summary() {
  say "run '$run_id' (instance $instance): ${#names[@]} processes: ${names[*]}"
  say "  run dir     $run_dir"
  say "  logs        $run_dir/logs/<role>-<id>.log"
  say "  supervisor  $launch_dir/supervisor.log (state: $launch_dir/procs/)"
  say "  metrics     $run_dir/metrics/"
  say "  status      ./deploy/lift status --run-id $run_id    (DDS view: lift-monitor --run-id $run_id status)"
  say "  stop        ./deploy/lift stop --run-id $run_id"
}

if [ "$wait_mode" -eq 1 ]; then
  print_summary
  supervise && rc=0 || rc=$?
  exit "$rc"
fi

# Background supervisor in its own session, detached from this terminal.
rm -f "$launch_dir/state"
setsid "${BASH_SOURCE[0]}" "${orig_args[@]}" --__supervisor </dev/null \
  >>"$launch_dir/supervisor.out" 2>&1 &
for _ in $(seq 1 100); do
  [ -f "$launch_dir/state" ] && break
  sleep 0.1
done
[ -f "$launch_dir/state" ] || die "the supervisor did not start within 10 s: see $launch_dir/supervisor.out"
print_summary
say "  supervisor pid $(cat "$launch_dir/supervisor.pid" 2>/dev/null || echo '?')"
