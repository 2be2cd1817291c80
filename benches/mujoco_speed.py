#!/usr/bin/env python3
"""MuJoCo's physics steps per second and Gymnasium's `env.step` rate on the same models, for the
ratios against `d2pc bench sim` and `d2pc bench env`.

Same protocol as `d2pc bench sim`: uniform random controls held for frame_skip steps, reset to the
reference state every 1000 control steps, one thread; then Gymnasium's v5 `env.step` with uniform
random actions, resetting on termination or truncation. Prints one JSON line per task.
Versions pinned in scripts/requirements.txt. Run: python benches/mujoco_speed.py [--steps N]
"""

import argparse
import json
import os
import time

import gymnasium
import mujoco
import numpy as np

ASSETS = os.path.join(os.path.dirname(gymnasium.__file__), "envs", "mujoco", "assets")
TASKS = {
    "hopper": ("hopper.xml", 4),
    "walker2d": ("walker2d_v5.xml", 4),
    "half_cheetah": ("half_cheetah.xml", 5),
    "ant": ("ant.xml", 5),
    "humanoid": ("humanoid.xml", 5),
    "inverted_double_pendulum": ("inverted_double_pendulum.xml", 5),
}


GYM_IDS = {
    "hopper": "Hopper-v5",
    "walker2d": "Walker2d-v5",
    "half_cheetah": "HalfCheetah-v5",
    "ant": "Ant-v5",
    "humanoid": "Humanoid-v5",
    "inverted_double_pendulum": "InvertedDoublePendulum-v5",
}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--env-steps", type=int, default=5000)
    args = parser.parse_args()
    for task, (xml, frame_skip) in TASKS.items():
        m = mujoco.MjModel.from_xml_path(os.path.join(ASSETS, xml))
        d = mujoco.MjData(m)
        rng = np.random.default_rng(0)
        lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
        done = 0
        start = time.perf_counter()
        while done < args.steps:
            d.ctrl[:] = rng.uniform(lo, hi)
            mujoco.mj_step(m, d, nstep=frame_skip)
            done += frame_skip
            if done % (1000 * frame_skip) == 0:
                mujoco.mj_resetData(m, d)
        rate = done / (time.perf_counter() - start)
        env = gymnasium.make(GYM_IDS[task])
        env.reset(seed=0)
        env.action_space.seed(0)
        start = time.perf_counter()
        for _ in range(args.env_steps):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            if terminated or truncated:
                env.reset()
        env_rate = args.env_steps / (time.perf_counter() - start)
        print(json.dumps({"task": task, "mujoco_steps_per_s": round(rate), "gymnasium_env_steps_per_s": round(env_rate)}))


if __name__ == "__main__":
    main()
