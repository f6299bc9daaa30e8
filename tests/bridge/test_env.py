#!/usr/bin/python3
"""A small environment speaking lift's bridge protocol, for the multi-process
tests (tests/bridge/): deterministic frames that show the action received,
MineDojo-style counters, a scene per setup, and faults on request.

Frames: byte i of env k's frame after a step is (offset + i) % 251, offset
from (episode seed, step, action); bytes 0..5 are the six action
components received, so a test reads the mapping back.

Faults (each fires once per process; with --fault-once FILE only while FILE
does not exist, and the fault creates it, so a restarted bridge is healthy):
  --die-after N       exit(3) at step request N+1, no reply
  --hang-after N      stop answering at step request N+1
  --bad-frame-after N step N+1 gives env 0 a frame of the wrong size
  --garbage-after N   step N+1 is answered with bytes that are no Reply
  --version V         claim protocol version V
  --bad-mapping       map two lift heads onto one component
  --frame HxW         claim frames of another size
"""

import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "bridge"))
import lift_bridge  # noqa: E402
import bridge_pb2 as pb  # noqa: E402

SIZES = [3, 3, 2, 3, 3, 3]
NAMES = ["forward_back", "left_right", "jump", "yaw", "pitch", "functional"]
COUNTERS = ["inventory.milk_bucket", "kill_entity.cow", "use_item.bucket"]
SCENES = {
    "milk_cow": (["grass block", "grass"], ["cow"], "bucket"),
    "shear_sheep": (["grass block"], ["sheep"], "shears"),
    "collect_logs": (["wood", "leaves"], [], "diamond axe"),
}
PATTERN = bytes(i % 251 for i in range(251 + 256 * 256 * 3))


def arg(flag, default=None, cast=int):
    if flag in sys.argv:
        return cast(sys.argv[sys.argv.index(flag) + 1])
    return default


class TestEnvironments(lift_bridge.Environments):
    name = "lift test env"

    def __init__(self):
        self.envs = {}
        self.steps_served = 0
        self.fault_once = arg("--fault-once", None, str)

    def fault(self, flag):
        n = arg(flag)
        if n is None or self.steps_served != n + 1:
            return False
        if self.fault_once:
            if os.path.exists(self.fault_once):
                return False
            open(self.fault_once, "w").close()
        return True

    def hello(self, hello):
        reply = lift_bridge.check_hello(hello, self.name)
        self.height, self.width = hello.height, hello.width
        self.max_steps = hello.max_steps
        frame = arg("--frame", None, str)
        if frame:
            reply.height, reply.width = (int(v) for v in frame.split("x"))
        version = arg("--version")
        if version is not None:
            reply.protocol_version = version
        space = reply.action_space
        space.sizes.extend(SIZES)
        space.names.extend(NAMES)
        space.noop.extend([0] * len(SIZES))

        def head(name, *values):
            lift_bridge.add_action_head(space, name, *values)

        head("move", [], [(0, 1)], [(0, 2)], [(1, 1)], [(1, 2)])
        head("jump", [], [(2, 1)])
        head("yaw", [], [(3, 1)], [(3, 2)])
        head("pitch", [], [(4, 1)], [(4, 2)] if "--bad-mapping" not in sys.argv else [(3, 2)])
        head("functional", [], [(5, 1)], [(5, 2)])
        reply.counter_names.extend(COUNTERS)
        return reply

    def observation(self, k, action):
        e = self.envs[k]
        n = self.height * self.width * 3
        offset = (e["seed"] * 7 + e["step"] * 13 + sum(action) * 3) % 251
        frame = bytearray(PATTERN[offset:offset + n])
        frame[0:len(action)] = bytes(action)
        o = pb.Observation()
        o.env = k
        o.frame = bytes(frame)
        o.truncated = e["step"] >= self.max_steps
        o.counters.extend([e["milk"], e["kills"], e["milk"]])
        return o

    def reset(self, env, setup, world_seed, episode_seed):
        if setup not in SCENES and setup not in ("kill_cow", "hunt_chicken", "kill_sheep",
                                                 "kill_spider", "kill_zombie"):
            raise ValueError("unknown setup '%s'" % setup)
        self.envs[env] = {"seed": (world_seed * 31 + episode_seed) % 1000003, "step": 0, "milk": 0,
                          "kills": 0, "hits": 0}
        o = self.observation(env, [0] * len(SIZES))
        blocks, entities, item = SCENES.get(setup, (["grass block"], [setup.split("_")[-1]], "diamond sword"))
        o.scene.blocks_seen.extend(blocks)
        o.scene.entities_faced.extend(entities)
        o.scene.entity_distances.extend([2.0] * len(entities))
        o.scene.item_in_hand = item
        return o

    def step(self, env_actions):
        out = []
        for k, action in env_actions:
            if len(action) != len(SIZES) or any(not 0 <= v < s for v, s in zip(action, SIZES)):
                raise ValueError("bad action %r" % (action,))
            e = self.envs[k]
            e["step"] += 1
            if action[5] == 2:
                e["milk"] += 1
            if action[5] == 1:
                e["hits"] += 1
                e["kills"] = e["hits"] // 3
            out.append(self.observation(k, action))
        if self.fault("--bad-frame-after"):
            out[0].frame = out[0].frame[:-1]
        return out


def main():
    envs = TestEnvironments()

    def hooks(request, conn):
        if request.WhichOneof("body") != "step":
            return False
        envs.steps_served += 1
        if envs.fault("--die-after"):
            os._exit(3)
        if envs.fault("--hang-after"):
            time.sleep(3600)
        if envs.fault("--garbage-after"):
            lift_bridge.write_raw(conn, b"\xff\xfe this is not a Reply")
            return True
        return False

    lift_bridge.serve(envs, hooks=hooks)


if __name__ == "__main__":
    main()
