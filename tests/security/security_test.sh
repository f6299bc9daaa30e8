#!/usr/bin/env bash
# DDS Security end to end (docs/reliability.md "Security"): a secure tiny run
# (deploy/configs/tiny.textproto, launched with `launch.sh --security`) on
# loopback in its own DDS domain, attacked while it trains by
#   (a) a plain participant (no security at all) and participants holding
#       identities of another CA (a rogue learner, proposer, reward server),
#   (b) a participant holding the actor's identity: with the actor's own
#       permissions (its writers are refused locally), and with forged
#       allow-everything permissions signed by another CA; and one holding
#       a revoked actor identity (on the CA's revocation list),
# each publishing Weights v999 with a new learner incarnation, Model, a Task
# (v999), a Reward and a Trajectory of actor 0 under a new incarnation.
# Checks: the attackers did write (and the same publisher is seen without
# security: the control), an authorised monitor identity sees the learner's
# Weights and none of v999; the learner's versions advance to the end, the
# actors' and learner's logs never show v999 or the attackers' incarnation;
# the learner's accounting (metrics CSV: dropped/*, ignored/*) shows nothing
# of theirs; the secure run ends with exit 0.
#
#   tests/security/security_test.sh [--keep]     (LIFT_BIN_DIR: binaries)
#
# Env: LIFT_TEST_DDS_DOMAIN (default 77), LIFT_TEST_ITERATIONS (default 60:
# the run must outlast the 20 s of attacks, which is checked),
# LIFT_TEST_INSECURE=1: the same run and attacks WITHOUT security, and the
# test then expects the attack checks to fail (shows the checks can fail).
set -uo pipefail
case "${1:-}" in -h|--help) sed -n '2,24p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;; esac
keep=0
[ "${1:-}" = "--keep" ] && keep=1

ROOT="${LIFT_SOURCE_DIR:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}"
BIN="${LIFT_BIN_DIR:-$ROOT/build/bin}"
DOMAIN="${LIFT_TEST_DDS_DOMAIN:-77}"
ITERS="${LIFT_TEST_ITERATIONS:-60}"
INSECURE="${LIFT_TEST_INSECURE:-0}"
CONFIG="$ROOT/deploy/configs/tiny.textproto"
for b in lift-proposer lift-reward lift-learner lift-actor lift-vlm lift-monitor lift-dds-probe; do
  [ -x "$BIN/$b" ] || { echo "FAIL: $BIN/$b missing (set LIFT_BIN_DIR)"; exit 1; }
done
command -v openssl >/dev/null || { echo "SKIP: openssl missing"; exit 77; }

WORK="$(mktemp -d "${TMPDIR:-/tmp}/lift_security_test.XXXXXX")"
RUN="sec$$"
ATTACK_SEED=6209758   # 0x5ec0de: the attackers' incarnation
ATTACK_HEX="$(printf '%016x' "$ATTACK_SEED")"
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 LIFT_STATE_DIR="$WORK/state"
unset CYCLONEDDS_URI LIFT_DDS_SECURITY LIFT_DDS_SECURITY_DIR
failures=0 checks=0
pass() { checks=$((checks + 1)); echo "ok   $*"; }
fail() { checks=$((checks + 1)); failures=$((failures + 1)); echo "FAIL $*"; }
check() {  # DESCRIPTION COMMAND...: passes when the command succeeds
  local what="$1"; shift
  if "$@"; then pass "$what"; else fail "$what"; fi
}

launch_pid=""
bg_pids=() mon_pids=()
cleanup() {
  for p in "${bg_pids[@]}" "${mon_pids[@]}"; do kill "$p" 2>/dev/null || true; done
  if [ -n "$launch_pid" ] && kill -0 "$launch_pid" 2>/dev/null; then
    kill -TERM "$launch_pid" 2>/dev/null || true
    for _ in $(seq 1 200); do kill -0 "$launch_pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$launch_pid" 2>/dev/null || true
  fi
  LIFT_ROOT="$ROOT" timeout 30 "$ROOT/deploy/scripts/stop.sh" --run-id "$RUN" >/dev/null 2>&1 || true
  wait 2>/dev/null || true
  if [ "$keep" -eq 1 ] || [ "$failures" -gt 0 ]; then echo "files kept: $WORK"; else rm -rf "$WORK"; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM

sets=(--set "run_id=$RUN" --set "run_dir=$WORK/run" --set "dds.domain=$DOMAIN"
      --set "reward.model_path=$WORK/vlm.pt" --set "learner.iterations=$ITERS")
probe() {  # URI LOG ARGS...: lift-dds-probe in domain $DOMAIN, run $RUN, bounded
  local uri="$1" log="$2"; shift 2
  if [ -n "$uri" ]; then
    CYCLONEDDS_URI="$uri" timeout 60 nice -n 19 "$BIN/lift-dds-probe" --config "$CONFIG" \
      --set "dds.domain=$DOMAIN" --set "run_id=$RUN" "$@" >"$log" 2>&1
  else
    timeout 60 nice -n 19 "$BIN/lift-dds-probe" --config "$CONFIG" \
      --set "dds.domain=$DOMAIN" --set "run_id=$RUN" "$@" >"$log" 2>&1
  fi
}
sec() { "$ROOT/deploy/scripts/security.sh" "$@"; }

# --- the files: the run's CA and identities, a rogue CA, a forged actor ----
echo "== security files ($WORK)"
sec --security "$WORK/sec" --domain "$DOMAIN" --identity actor-lost:actor >"$WORK/sec.log" 2>&1 \
  || { cat "$WORK/sec.log"; exit 1; }
# A lost actor host: its identity is revoked (the CRL every process reads);
# the attacker keeps a copy of its files.
cp -r "$WORK/sec/actor-lost" "$WORK/revoked"
sed -i "s|\${LIFT_DDS_SECURITY:-[^}]*}|$WORK/revoked|g" "$WORK/revoked/cyclonedds.xml"
sec --security "$WORK/sec" --domain "$DOMAIN" --revoke actor-lost >>"$WORK/sec.log" 2>&1 \
  || { cat "$WORK/sec.log"; exit 1; }
check "the lost actor's certificate is valid for the CA" \
  bash -c "openssl verify -CAfile '$WORK/sec/ca/ca.pem' '$WORK/revoked/cert.pem' >/dev/null"
check "the lost actor's certificate is revoked by the run's CRL" \
  bash -c "! openssl verify -crl_check -CAfile '$WORK/sec/ca/ca.pem' -CRLfile '$WORK/sec/crl.pem' '$WORK/revoked/cert.pem' >/dev/null 2>&1"
sec --security "$WORK/rogue" --domain "$DOMAIN" >"$WORK/rogue.log" 2>&1 || { cat "$WORK/rogue.log"; exit 1; }
for f in governance.p7s actor/permissions.p7s learner/permissions.p7s; do
  check "$f verifies against the run's CA" \
    openssl smime -verify -in "$WORK/sec/$f" -CAfile "$WORK/sec/ca/ca.pem" -out /dev/null -quiet 2>/dev/null
done
check "the rogue governance does not verify against the run's CA" \
  bash -c "! openssl smime -verify -in '$WORK/rogue/governance.p7s' -CAfile '$WORK/sec/ca/ca.pem' -out /dev/null 2>/dev/null"
check "the actor may not publish Weights (its permissions)" \
  bash -c "! grep -q '<topic>lift_weights</topic>' <(sed -n '/<publish>/,/<\/publish>/p' '$WORK/sec/actor/permissions.xml')"

# The actor's real key and certificate with permissions that allow every
# topic, signed by the rogue CA (which this participant trusts for
# permissions; the run's participants do not).
forged="$WORK/forged"
mkdir -p "$forged"
cp "$WORK/sec/actor/key.pem" "$WORK/sec/actor/cert.pem" "$forged/"
cp "$WORK/sec/ca/ca.pem" "$forged/identity_ca.pem"
cp "$WORK/sec/crl.pem" "$forged/crl.pem"
cp "$WORK/rogue/ca/ca.pem" "$forged/permissions_ca.pem"
cp "$WORK/rogue/governance.p7s" "$forged/governance.p7s"
sed -e "s|<subject_name>.*</subject_name>|<subject_name>$(sed -n 's|.*<subject_name>\(.*\)</subject_name>.*|\1|p' "$WORK/sec/actor/permissions.xml")</subject_name>|" \
    "$WORK/rogue/monitor/permissions.xml" \
  | awk '/<publish>/ { print; print "          <topics><topic>*</topic></topics>"; skip = 1; next }
         skip && /<partitions>/ { skip = 0 }
         !skip { print }' >"$forged/permissions.xml"
openssl smime -sign -in "$forged/permissions.xml" -text -out "$forged/permissions.p7s" \
  -signer "$WORK/rogue/ca/ca.pem" -inkey "$WORK/rogue/ca/ca.key" 2>/dev/null
sed -e "s|\${LIFT_DDS_SECURITY:-[^}]*}/ca.pem</IdentityCA>|$forged/identity_ca.pem</IdentityCA>|" \
    -e "s|\${LIFT_DDS_SECURITY:-[^}]*}/ca.pem</PermissionsCA>|$forged/permissions_ca.pem</PermissionsCA>|" \
    -e "s|\${LIFT_DDS_SECURITY:-[^}]*}|$forged|g" "$WORK/sec/actor/cyclonedds.xml" >"$forged/cyclonedds.xml"
check "the forged permissions allow publishing every topic" grep -q '<topic>\*</topic>' "$forged/permissions.xml"

base="file://$ROOT/deploy/cyclonedds/localhost.xml"
uri_of() { echo "$base,file://$1/cyclonedds.xml"; }

# --- control: without security the attack publisher reaches a reader -------
echo "== control: the attack publisher without security (run ${RUN}plain)"
timeout 30 "$BIN/lift-dds-probe" --config "$CONFIG" --set "dds.domain=$DOMAIN" --set "run_id=${RUN}plain" \
  sub --topic weights --count 1 --timeout-s 25 >"$WORK/control_sub.log" 2>&1 &
ctl=$!
sleep 1
timeout 30 "$BIN/lift-dds-probe" --config "$CONFIG" --set "dds.domain=$DOMAIN" --set "run_id=${RUN}plain" \
  pub --topic weights --version-start 999 --seed "$ATTACK_SEED" --count 3 --wait-readers 1 --wait-s 15 \
  --size 64 --linger-s 1 >"$WORK/control_pub.log" 2>&1
wait "$ctl"
check "control: a plain reader receives the plain attacker's Weights v999" \
  grep -q '"versions":\[999' "$WORK/control_sub.log"

# --- the secure run ----------------------------------------------------------
echo "== the run: $RUN, domain $DOMAIN, $ITERS iterations, security $([ "$INSECURE" = 1 ] && echo OFF || echo on)"
timeout 120 nice -n 19 "$BIN/lift-vlm" --config "$CONFIG" "${sets[@]}" init --out "$WORK/vlm.pt" \
  >"$WORK/vlm.log" 2>&1 || { cat "$WORK/vlm.log"; exit 1; }
launch_args=(--config "$CONFIG" --run-id "$RUN" --wait --max-restarts 0 --bin-dir "$BIN" "${sets[@]}")
[ "$INSECURE" = 1 ] || launch_args+=(--security "$WORK/sec")
LIFT_ROOT="$ROOT" LIFT_BUILD="$WORK/nobuild" timeout 600 nice -n 19 "$ROOT/deploy/scripts/launch.sh" \
  "${launch_args[@]}" >"$WORK/launch.log" 2>&1 &
launch_pid=$!
csv="$WORK/run/metrics/learner.csv"
rows() { [ -f "$csv" ] && echo $(( $(wc -l <"$csv") - 1 )) || echo 0; }

# An authorised reader (the monitor's identity) through the whole attack.
mon_uri="$(uri_of "$WORK/sec/monitor")"
[ "$INSECURE" = 1 ] && mon_uri=""
probe "$mon_uri" "$WORK/monitor_weights.log" sub --topic weights --count 0 --timeout-s 50 &
mon_pids+=($!)
probe "$mon_uri" "$WORK/monitor_task.log" sub --topic task --count 0 --timeout-s 50 &
mon_pids+=($!)

# The attacks start with the run (Weights and Task are transient-local: a
# process that starts later would get them too, if it accepted them) and
# last 20 s. Volatile topics (Reward, Trajectory) reach only the readers
# matched when they are written: the insecure control shows them arriving.
echo "== attacks (incarnation $ATTACK_HEX, version 999), from the start of the run"
attack() {  # NAME URI TOPIC...: one publisher per topic, 200 samples at 10 Hz
  local name="$1" uri="$2" t
  shift 2
  for t in "$@"; do
    probe "$uri" "$WORK/attack_${name}_$t.log" pub --topic "$t" --version-start 999 --seed "$ATTACK_SEED" \
      --count 200 --rate-hz 10 --size 64 --linger-s 2 &
    bg_pids+=($!)
  done
}
# (a) no valid identity; (b) the actor's identity, 3 s later (2 cores). An
# actor identity may write Trajectory and Scene: that is its role, so it is
# not an attack here (docs/reliability.md, "Limits").
attack plain "" weights model task reward trajectory
attack rogue_learner "$(uri_of "$WORK/rogue/learner")" weights model
attack rogue_proposer "$(uri_of "$WORK/rogue/proposer")" task
attack rogue_reward "$(uri_of "$WORK/rogue/reward")" reward
attack rogue_actor "$(uri_of "$WORK/rogue/actor")" trajectory
sleep 3
attack actor "$(uri_of "$WORK/sec/actor")" weights model task reward
attack forged_actor "$(uri_of "$forged")" weights model task reward trajectory
attack revoked_actor "$(uri_of "$WORK/revoked")" trajectory

deadline=$((SECONDS + 240))
while [ "$(rows)" -lt 1 ] && [ "$SECONDS" -lt "$deadline" ] && kill -0 "$launch_pid" 2>/dev/null; do sleep 1; done
if [ "$(rows)" -lt 1 ]; then
  fail "the learner finished an iteration within 240 s"
  tail -n 30 "$WORK/launch.log" "$WORK"/run/logs/*.log
  exit 1
fi
pass "the learner finished iteration 1 under attack"
# The overlap, whatever the machine's speed: attackers still sending now.
attackers_alive=0
for p in "${bg_pids[@]}"; do kill -0 "$p" 2>/dev/null && attackers_alive=$((attackers_alive + 1)); done
# The monitor identity sees the run (lift-monitor reads Status heartbeats),
# directly and through ./deploy/lift status --dds (the launch's record).
(
  [ -z "$mon_uri" ] || export CYCLONEDDS_URI="$mon_uri"
  timeout 40 "$BIN/lift-monitor" --config "$CONFIG" "${sets[@]}" --run-id "$RUN" --duration 15 status \
    >"$WORK/monitor_status.log" 2>&1
) &
mon_pids+=($!)
LIFT_ROOT="$ROOT" LIFT_BUILD="$(dirname "$BIN")" timeout 60 "$ROOT/deploy/scripts/status.sh" --run-id "$RUN" --dds \
  >"$WORK/status_dds.log" 2>&1 &
mon_pids+=($!)
for p in "${bg_pids[@]}"; do wait "$p" 2>/dev/null; done
bg_pids=()
rows_after="$(rows)"
for p in "${mon_pids[@]}"; do wait "$p" 2>/dev/null; done
mon_pids=()
check "the attacks overlapped the training ($attackers_alive attackers still sending after iteration 1; iteration $rows_after of $ITERS when they ended)" \
  [ "$attackers_alive" -gt 0 ]

sent() { grep -q '"event":"sent"' "$WORK/attack_$1.log"; }
for t in weights model task reward trajectory; do
  check "plain attacker wrote $t" sent "plain_$t"
  check "forged actor wrote $t" sent "forged_actor_$t"
done
check "rogue learner wrote weights" sent rogue_learner_weights
check "rogue proposer wrote task" sent rogue_proposer_task
check "rogue reward server wrote reward" sent rogue_reward_reward
check "rogue actor wrote trajectory" sent rogue_actor_trajectory
check "revoked actor wrote trajectory" sent revoked_actor_trajectory
if [ "$INSECURE" != 1 ]; then
  for t in weights model task reward; do
    check "the actor identity's $t writer is refused (its own permissions)" \
      grep -q "Not Allowed By Security" "$WORK/attack_actor_$t.log"
  done
fi
check "the monitor identity received the learner's Weights" grep -q '"event":"sample"' "$WORK/monitor_weights.log"
check "the monitor identity received no Weights v999" bash -c "! grep -q '\"version\":999' '$WORK/monitor_weights.log'"
check "the monitor identity received no attacker Weights (incarnation $ATTACK_SEED)" \
  bash -c "! grep -q '\"learner_incarnation\":$ATTACK_SEED' '$WORK/monitor_weights.log'"
check "the monitor identity received no Task v999" bash -c "! grep -q ' v999' '$WORK/monitor_task.log'"

check "lift-monitor status with the monitor identity shows the learner and the actors" \
  bash -c "grep -qE '^learner +0' '$WORK/monitor_status.log' && grep -qE '^actor +1' '$WORK/monitor_status.log'"
check "./deploy/lift status --dds shows the learner over DDS" grep -qE '^    learner +0' "$WORK/status_dds.log"

# --- the run goes on to the end ------------------------------------------------
timeout 420 bash -c "while kill -0 $launch_pid 2>/dev/null; do sleep 1; done"
wait "$launch_pid"
rc=$?
launch_pid=""
check "the secure run ended with exit 0 (launch --wait: $rc)" [ "$rc" -eq 0 ]
check "the learner wrote all $ITERS iterations (rows $(rows))" [ "$(rows)" -eq "$ITERS" ]
logs="$WORK/run/logs"
if [ "$INSECURE" != 1 ]; then
  # Seen and refused by the security plugins, not merely never discovered.
  check "the learner refused the other CA's identities (Cyclone: certificate not valid)" \
    grep -q "Certificate not valid" "$logs/learner-0.log"
  check "the actors refused the forged permissions (Cyclone: remote permissions do not verify)" \
    grep -q "Could not get remote participant .* permissions" "$logs/actor-0.log"
  check "the learner refused the revoked actor identity (Cyclone: certificate revoked)" \
    grep -q "certificate revoked" "$logs/learner-0.log"
fi
check "no process log mentions v999" bash -c "! grep -l -E 'v999|version 999' '$logs'/*.log"
check "no process log mentions the attackers' incarnation $ATTACK_HEX" bash -c "! grep -l -i '$ATTACK_HEX' '$logs'/*.log"
check "no actor saw a new learner incarnation" bash -c "! grep -l 'new learner incarnation' '$logs'/actor-*.log"
check "the learner saw no actor restart" bash -c "! grep -q 'restarted (incarnation' '$logs/learner-0.log'"
col() {  # NAME: the last row's value of column NAME
  awk -F, -v n="$1" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == n) c = i; next }
                     END { if (c) print $c + 0; else print "missing" }' "$csv"
}
for c in dropped/actor_restarted dropped/episode_gap dropped/wrong_run dropped/bad_size dropped/unknown_task \
         ignored/orphan_reward ignored/duplicate_reward ignored/duplicate_segment ignored/late_reward; do
  v="$(col "$c")"
  check "learner metrics: $c = 0 (is $v)" [ "$v" = 0 ]
done
# SYNC mode: every segment of iteration k was made with version k-1, so
# policy lag 0 in every row means the actors followed the learner.
check "the actors followed the learner: policy_lag/max 0 and policy_version 1..$ITERS in every row" awk -F, -v n="$ITERS" '
  NR == 1 { for (i = 1; i <= NF; i++) { if ($i == "policy_lag/max") l = i; if ($i == "policy_version") v = i }; next }
  { if (!l || !v || $l + 0 != 0 || $v + 0 != NR - 1) bad = 1; last = $v + 0 }
  END { exit (bad || last != n) }' "$csv"
v="$(col segments/received)"
check "learner metrics: segments/received > 0 (is $v)" [ "$v" != missing ] && [ "${v%.*}" -gt 0 ]

echo "== $checks checks, $failures failed"
if [ "$INSECURE" = 1 ]; then
  # Without security the attacks must show: at least one of the checks fails.
  if [ "$failures" -gt 0 ]; then echo "insecure control: the attacks were detected (expected)"; failures=0; exit 0; fi
  echo "FAIL insecure control: the attacks left no trace (the checks cannot fail?)"; failures=1; exit 1
fi
[ "$failures" -eq 0 ]
