#!/usr/bin/env python3
"""MuJoCo's physics steps per second and Gymnasium's `env.step` rate on the same models, for the
ratios against `d2pc bench sim` and `d2pc bench env`.

Same protocol as `d2pc bench sim`: uniform random controls held for frame_skip steps, reset to the
reference state every 1000 control steps, one thread; then Gymnasium's v5 `env.step` with uniform
random actions, resetting on termination or truncation. Prints one JSON line per task; with
`--d2pc <binary>` it runs `d2pc bench sim` / `bench env` interleaved with its own measurements,
task by task for several rounds, and prints the README's ratio tables (medians over the rounds,
since a shared machine's speed drifts).
Versions pinned in scripts/requirements.txt. Run: python benches/mujoco_speed.py [--steps N]
[--d2pc target/x86_64-unknown-linux-gnu/release/d2pc --rounds 3 --physics native|rapier]
"""

import argparse
import json
import os
import statistics
import subprocess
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


def measure(task, steps, env_steps):
    """MuJoCo's `mj_step` rate and Gymnasium's `env.step` rate on `task`."""
    xml, frame_skip = TASKS[task]
    m = mujoco.MjModel.from_xml_path(os.path.join(ASSETS, xml))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    done = 0
    start = time.perf_counter()
    while done < steps:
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
    for _ in range(env_steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    env_rate = env_steps / (time.perf_counter() - start)
    return rate, env_rate


def d2pc_rate(binary, what, task, steps, physics):
    """One `d2pc bench sim|env` figure."""
    out = subprocess.run([binary, "bench", what, "--env", task, "--steps", str(steps), "--physics", physics], capture_output=True, text=True, check=True)
    line = json.loads(out.stdout.strip().splitlines()[-1])
    return line["steps_per_s" if what == "sim" else "env_steps_per_s"]


def tables(binary, tasks, steps, env_steps, rounds, physics):
    """Both sides interleaved task by task, `rounds` times; Markdown tables of the median rates
    and of the median of the per-round ratios (the machine's speed drifts between rounds)."""
    rows = {t: [] for t in tasks}
    for _ in range(rounds):
        for t in tasks:
            ours_sim = d2pc_rate(binary, "sim", t, steps, physics)
            mj, gym = measure(t, steps, env_steps)
            ours_env = d2pc_rate(binary, "env", t, env_steps, physics)
            rows[t].append((ours_sim, mj, ours_env, gym))
    med = statistics.median
    print(f"Physics steps per second, d2pc on the {physics} backend (median of {rounds} interleaved rounds; ratio: median of the rounds' ratios)\n")
    print("| task | d2pc steps/s | MuJoCo steps/s | ratio |\n| --- | ---: | ---: | ---: |")
    for t in tasks:
        r = rows[t]
        print(f"| {t} | {med(x[0] for x in r):,.0f} | {med(x[1] for x in r):,.0f} | {med(x[0] / x[1] for x in r):.2f}× |")
    print(f"\nEnvironment steps per second\n")
    print("| task | d2pc env steps/s | Gymnasium env.step/s | ratio |\n| --- | ---: | ---: | ---: |")
    for t in tasks:
        r = rows[t]
        print(f"| {t} | {med(x[2] for x in r):,.0f} | {med(x[3] for x in r):,.0f} | {med(x[2] / x[3] for x in r):.2f}× |")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--env-steps", type=int, default=5000)
    parser.add_argument("--tasks", default=",".join(TASKS), help="comma-separated short names")
    parser.add_argument("--d2pc", help="path of the d2pc binary: measure both sides interleaved and print the ratio tables")
    parser.add_argument("--rounds", type=int, default=3, help="with --d2pc: interleaved rounds")
    parser.add_argument("--physics", default="native", choices=["native", "rapier"], help="with --d2pc: the backend d2pc runs on")
    args = parser.parse_args()
    tasks = args.tasks.split(",")
    if args.d2pc:
        tables(args.d2pc, tasks, args.steps, args.env_steps, args.rounds, args.physics)
        return
    for task in tasks:
        rate, env_rate = measure(task, args.steps, args.env_steps)
        print(json.dumps({"task": task, "mujoco_steps_per_s": round(rate), "gymnasium_env_steps_per_s": round(env_rate)}))


if __name__ == "__main__":
    main()
