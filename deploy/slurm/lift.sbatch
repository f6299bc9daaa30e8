#!/usr/bin/env bash
# lift as a Slurm heterogeneous job: component 0 is the head (learner,
# proposer, reward servers) on one node, component 1 the actor nodes.
# Scaling actors = the --nodes of component 1 (times ACTORS_PER_NODE).
#
#   sbatch deploy/slurm/lift.sbatch                       # from the repo root
#   LIFT_CONFIG=deploy/configs/default.textproto ACTORS_PER_NODE=4 sbatch deploy/slurm/lift.sbatch
#   LIFT_SECURITY=/shared/lift-sec sbatch deploy/slurm/lift.sbatch   # DDS Security
#
# Needs: the repo built on a shared path (or the same path on every node),
# UDP ports 7410-7443 open between the nodes, LIFT_IFACE naming the
# interface the nodes share (default: the one routing to the head).
# Actor nodes need no shared files: logs go to node-local run dirs.
# LIFT_SECURITY=DIR: DDS Security (./deploy/lift config --security DIR
# --domain D, made beforehand); DIR must be readable at the same path on
# every node (shared, or copied) and should not hold DIR/ca/ (the CA key).
#SBATCH --job-name=lift
#SBATCH --output=lift-%j.out
#SBATCH --time=12:00:00
#SBATCH --nodes=1 --ntasks=1 --cpus-per-task=16 --mem=32G
#SBATCH hetjob
#SBATCH --nodes=2 --ntasks-per-node=1 --cpus-per-task=16 --mem=16G
set -euo pipefail

cd "${SLURM_SUBMIT_DIR:-$PWD}"
config="${LIFT_CONFIG:-deploy/configs/tiny.textproto}"
per_node="${ACTORS_PER_NODE:-2}"
run_id="${LIFT_RUN_ID:-slurm-${SLURM_JOB_ID:-0}}"
security="${LIFT_SECURITY:-}"
if [ -n "$security" ]; then
  [ -d "$security" ] || { echo "lift slurm: LIFT_SECURITY '$security' is not a directory" >&2; exit 2; }
  security="$(cd "$security" && pwd)"
  [ ! -e "$security/ca/ca.key" ] \
    || echo "lift slurm: warning: $security/ca/ca.key (the CA key) is visible to the job; keep it elsewhere" >&2
fi
head="$(scontrol show hostnames "$SLURM_JOB_NODELIST_HET_GROUP_0" | head -1)"
mapfile -t actor_nodes < <(scontrol show hostnames "$SLURM_JOB_NODELIST_HET_GROUP_1")
actors=$(( ${#actor_nodes[@]} * per_node ))
peers="$(IFS=,; echo "$head,${actor_nodes[*]}")"
echo "lift slurm: run $run_id, head $head, ${#actor_nodes[@]} actor nodes x $per_node = $actors actors${security:+, DDS Security $security}"

case "$run_id" in
  *[!A-Za-z0-9_-]*|"") echo "lift slurm: run id '$run_id' may hold only letters, digits, _ and -" >&2; exit 2 ;;
esac

# Each node writes its own Cyclone config (its own interface address, in a
# private temporary directory), same peers everywhere, then runs its part
# under the lift supervisor. Job values reach the node scripts as positional
# arguments, never spliced into the script text.
node_script='
  set -euo pipefail
  peers="$1" config="$2" run_id="$3" actors="$4" role="$5" security="$6"
  extra=()
  # DDS Security: launch gives each role process its identity.
  [ -z "$security" ] || extra+=(--security "$security")
  if [ "$role" = actor ]; then
    # Actor node k runs ids k*per_node .. k*per_node+per_node-1 with a
    # node-local run dir (SLURM_PROCID is this node'"'"'s index).
    per_node="$7"
    extra+=(--actors "$per_node" --first-id "$((SLURM_PROCID * per_node))"
            --set "run_dir=${TMPDIR:-/tmp}/lift-runs/$run_id")
  fi
  tmp="$(mktemp -d "${TMPDIR:-/tmp}/lift-$run_id.XXXXXX")"
  cfg="$tmp/cyclone.xml"
  ./deploy/lift config --peers "$peers" ${LIFT_IFACE:+--interface "$LIFT_IFACE"} --max-participants 16 \
    --out "$cfg" >/dev/null
  exec ./deploy/lift launch --role "$role" --config "$config" --run-id "$run_id" \
    --set "num_actors=$actors" --set "dds.cyclone_config=$cfg" --wait "${extra[@]}"'

srun --het-group=0 --kill-on-bad-exit=0 bash -c "$node_script" lift-node \
  "$peers" "$config" "$run_id" "$actors" learner,proposer,reward "$security" &
head_step=$!
srun --het-group=1 --kill-on-bad-exit=0 bash -c "$node_script" lift-node \
  "$peers" "$config" "$run_id" "$actors" actor "$security" "$per_node" &
actor_step=$!

# The run ends when the learner finishes: then stop the actors (srun
# forwards SIGTERM to their supervisors, which stop them cleanly).
rc=0
wait "$head_step" || rc=$?
kill -TERM "$actor_step" 2>/dev/null || true
wait "$actor_step" || true
echo "lift slurm: head finished with exit code $rc"
exit "$rc"
