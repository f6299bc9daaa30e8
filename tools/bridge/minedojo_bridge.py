#!/usr/bin/env python3
"""MineDojo behind lift's environment bridge (docs/bridge.md).

Runs K MineDojo environments for one lift actor and answers its requests
(msgs/bridge.proto, protocol version 1). The actor starts it:

  actor { bridge { command: "PYTHONPATH=build/python python3 tools/bridge/minedojo_bridge.py" } }

or it listens on a socket (`--socket PATH`, then actor.bridge.socket).

Setups follow the paper's reference implementation (the MineDojo tasks
LiFT trains and evaluates on, with its overrides: mobs spawned at
x in [-4, 4], y 1, z in [5, 8] in front of the agent, sunflower_plains
except the forest for logs, mob spawning off, spider and zombie at night),
the frame is MineDojo's `rgb` at world.height x world.width, the counters
are MineDojo's inventory / kill_entity / use_item / mine_block deltas
since reset, and the scene is a lidar fan (pitch and yaw +-45 degrees,
range 20) as the paper's prompt describes it.

Action mapping (MineDojo's NN action space, MultiDiscrete
[3, 3, 4, 25, 25, 8, 244, 36], camera bins of 15 degrees with 12 = no turn):
  lift move     forward/back -> forward_back 1/2; left/right -> left_right 1/2
  lift jump     -> jump_sneak_sprint 1
  lift yaw      left/right (15 degrees) -> camera_yaw 11/13
  lift pitch    up/down (15 degrees) -> camera_pitch 11/13 (MineDojo pitch grows downwards)
  lift functional attack -> functional 3, use -> functional 1
Craft, equip, place, destroy, drop, sneak and sprint stay at their no-op.

It needs MineDojo (pip, Java 8, Minecraft's assets: docs.minedojo.org);
none of that exists on the machine lift is developed on, so this file is
written against MineDojo's documented API and has not been run there.
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lift_bridge  # noqa: E402
import bridge_pb2 as pb  # noqa: E402

# lift setup -> (MineDojo task id, biome, night). LiFT's eight tasks.
SETUPS = {
    "milk_cow": ("harvest_milk_with_empty_bucket_and_cow", "sunflower_plains", False),
    "shear_sheep": ("harvest_wool_with_shears_and_sheep", "sunflower_plains", False),
    "hunt_chicken": ("harvest_1_chicken", "sunflower_plains", False),
    "collect_logs": ("harvest_1_log", "forest", False),
    "kill_cow": ("combat_cow_plains_diamond_armors_diamond_sword_shield", "sunflower_plains", False),
    "kill_sheep": ("combat_sheep_plains_diamond_armors_diamond_sword_shield", "sunflower_plains", False),
    "kill_spider": ("combat_spider_plains_diamond_armors_diamond_sword_shield", "sunflower_plains", True),
    "kill_zombie": ("combat_zombie_plains_diamond_armors_diamond_sword_shield", "sunflower_plains", True),
}
# hunt_chicken: LiFT adds the chicken the MineDojo task lacks.
EXTRA_MOBS = {"hunt_chicken": ["chicken"]}

SIZES = [3, 3, 4, 25, 25, 8, 244, 36]
NAMES = ["forward_back", "left_right", "jump_sneak_sprint", "camera_pitch", "camera_yaw",
         "functional", "craft_argument", "inventory_slot"]
NOOP = [0, 0, 0, 12, 12, 0, 0, 0]
CAMERA_NOOP = 12

# lift's counters that MineDojo reports (world::Counters::FlatNames names).
ITEMS = ["bucket", "milk_bucket", "water_bucket", "shears", "wool", "beef", "mutton", "porkchop",
         "chicken", "leather", "feather", "log", "diamond_sword", "diamond_axe"]
LIFT_ITEM_NAMES = {"chicken": "raw_chicken"}  # MineDojo name -> lift name where they differ
SPECIES = ["cow", "sheep", "pig", "chicken", "horse", "spider", "zombie"]

# Lidar fan for the scene: pitch and yaw in -45..45 degrees, 20 blocks.
RAYS = [(math.radians(p), math.radians(y), 20.0) for p in range(-45, 46, 15) for y in range(-45, 46, 15)]


def action_space():
    space = pb.ActionSpace()
    space.sizes.extend(SIZES)
    space.names.extend(NAMES)
    space.noop.extend(NOOP)

    def head(name, *values):
        lift_bridge.add_action_head(space, name, *values)

    head("move", [], [(0, 1)], [(0, 2)], [(1, 1)], [(1, 2)])
    head("jump", [], [(2, 1)])
    head("yaw", [], [(4, CAMERA_NOOP - 1)], [(4, CAMERA_NOOP + 1)])
    head("pitch", [], [(3, CAMERA_NOOP - 1)], [(3, CAMERA_NOOP + 1)])
    head("functional", [], [(5, 3)], [(5, 1)])
    return space


def counter_names(lift_names):
    names = []
    for item in ITEMS:
        lift_item = LIFT_ITEM_NAMES.get(item, item)
        for group in ("inventory", "use_item"):
            if "%s.%s" % (group, lift_item) in lift_names:
                names.append("%s.%s" % (group, lift_item))
    for s in SPECIES:
        if "kill_entity." + s in lift_names:
            names.append("kill_entity." + s)
    if "mine_block.log" in lift_names:
        names.append("mine_block.log")
    return names


class MineDojoEnvironments(lift_bridge.Environments):
    name = "minedojo"

    def __init__(self):
        import minedojo  # here, so that --help works without it
        import numpy
        self.minedojo = minedojo
        self.numpy = numpy
        self.envs = {}  # k -> dict(env, key, start counters, steps)

    def hello(self, hello):
        self.height, self.width = hello.height, hello.width
        self.max_steps = hello.max_steps
        self.num_envs = hello.num_envs
        reply = lift_bridge.check_hello(hello, "minedojo " + getattr(self.minedojo, "__version__", "?"))
        reply.action_space.CopyFrom(action_space())
        self.counters = counter_names(set(hello.lift_counter_names))
        reply.counter_names.extend(self.counters)
        return reply

    def make(self, setup, world_seed, episode_seed):
        task_id, biome, _night = SETUPS[setup]
        kwargs = dict(
            task_id=task_id,
            image_size=(self.height, self.width),
            world_seed=world_seed,
            seed=episode_seed % (2 ** 31),
            specified_biome=biome,
            initial_mob_spawn_range_low=(-4, 1, 5),
            initial_mob_spawn_range_high=(4, 1, 8),
            allow_mob_spawn=False,
            use_lidar=True,
            lidar_rays=RAYS,
            fast_reset=False,
        )
        if setup in EXTRA_MOBS:
            kwargs["initial_mobs"] = EXTRA_MOBS[setup]
        # Night for spider and zombie comes with MineDojo's combat task specs.
        return self.minedojo.make(**kwargs)

    def counts(self, obs):
        inventory = {}
        for name, quantity in zip(obs["inventory"]["name"], obs["inventory"]["quantity"]):
            name = str(name).replace(" ", "_")
            inventory[name] = inventory.get(name, 0) + int(quantity)
        out = {}
        for item in ITEMS:
            lift_item = LIFT_ITEM_NAMES.get(item, item)
            out["inventory." + lift_item] = inventory.get(item, 0)
            out["use_item." + lift_item] = int(obs["use_item"].get(item, 0)) if "use_item" in obs else 0
        for s in SPECIES:
            out["kill_entity." + s] = int(obs["kill_entity"].get(s, 0)) if "kill_entity" in obs else 0
        out["mine_block.log"] = int(obs["mine_block"].get("log", 0)) if "mine_block" in obs else 0
        return out

    def observation(self, k, obs, done=False):
        e = self.envs[k]
        o = pb.Observation()
        o.env = k
        rgb = obs["rgb"]  # (3, H, W) uint8
        o.frame = rgb.transpose(1, 2, 0).tobytes()
        counts = self.counts(obs)
        o.counters.extend([counts.get(n, 0) - e["start"].get(n, 0) for n in self.counters])
        o.terminal = bool(done) and obs["life_stats"]["life"].item() <= 0
        o.truncated = e["steps"] >= self.max_steps
        return o, obs

    def scene(self, o, obs):
        rays = obs.get("rays", {})
        blocks, entities, distances = {}, {}, {}
        for name in rays.get("block_name", []):
            name = str(name).replace("_", " ")
            if name != "air":
                blocks[name] = blocks.get(name, 0) + 1
        for name, d in zip(rays.get("entity_name", []), rays.get("entity_distance", [])):
            name = str(name)
            if name != "null" and d >= 0:
                distances[name] = min(float(d), distances.get(name, 1e9))
        o.scene.blocks_seen.extend(sorted(blocks, key=lambda b: -blocks[b]))
        for name in sorted(distances, key=distances.get):
            o.scene.entities_faced.append(name)
            o.scene.entity_distances.append(distances[name])
        held = str(obs["equipment"]["name"][0]).replace("_", " ")
        o.scene.item_in_hand = "" if held == "air" else held
        o.scene.night = SETUPS[self.envs[o.env]["setup"]][2]

    def reset(self, env, setup, world_seed, episode_seed):
        if setup not in SETUPS:
            raise ValueError("unknown setup '%s' (MineDojo bridge has %s)" % (setup, ", ".join(SETUPS)))
        key = (setup, world_seed)
        e = self.envs.get(env)
        if e is None or e["key"] != key:
            # Another task or world: a new MineDojo environment (and JVM).
            if e is not None:
                e["env"].close()
            e = {"env": self.make(setup, world_seed, episode_seed), "key": key}
            self.envs[env] = e
        e["setup"] = setup
        obs = e["env"].reset()
        e["steps"] = 0
        e["start"] = {}
        e["start"] = self.counts(obs)
        o, obs = self.observation(env, obs)
        self.scene(o, obs)
        return o

    def step(self, env_actions):
        out = []
        for k, action in env_actions:
            e = self.envs[k]
            obs, _reward, done, _info = e["env"].step(self.numpy.asarray(action))
            e["steps"] += 1
            o, _ = self.observation(k, obs, done)
            out.append(o)
        return out

    def close(self):
        for e in self.envs.values():
            e["env"].close()


if __name__ == "__main__":
    if "--help" in sys.argv:
        print(__doc__)
        sys.exit(0)
    lift_bridge.serve(MineDojoEnvironments())
