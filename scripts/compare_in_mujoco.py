#!/usr/bin/env python3
"""Each run's final policy on our simulator and in MuJoCo, from the same reset states.

For every run given and evaluation seed k = seed … seed+N−1: Gymnasium's task is reset with seed
k, and its reset state (qpos, qvel) starts two episodes of the run's deterministic policy
(`checkpoints/policy.json`, evaluated by `eval_in_mujoco.load_policy` for both): one in Gymnasium's
MuJoCo task, one in `d2pc sim --physics <backend>` after setting that same state. Prints a Markdown
table per run: both mean returns, the median and the smallest per-episode return ratio (ours /
MuJoCo), the mean episode lengths, and what ended the MuJoCo episodes (for the planar tasks: the
torso height, else the pitch or the Hopper's state bound, or the time limit).
Versions pinned in scripts/requirements.txt. Run: python scripts/compare_in_mujoco.py
--d2pc target/x86_64-unknown-linux-gnu/release/d2pc runs/hopper/hopper-* [--episodes 10]
[--physics native|rapier]
"""

import argparse
import json
import os
import statistics
import subprocess

import gymnasium
import numpy as np

from eval_in_mujoco import episode, load_policy

# Gymnasium v5's healthy torso heights (open ranges) of the planar tasks.
HEALTHY_Z = {"Hopper-v5": (0.7, float("inf")), "Walker2d-v5": (0.8, 2.0)}
LIMIT = 1000


class Simulator:
    """A `d2pc sim` process: one JSON request per line, one answer per line."""

    def __init__(self, binary, env, physics):
        self.proc = subprocess.Popen([binary, "sim", "--env", env, "--physics", physics], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, bufsize=1)

    def ask(self, request):
        self.proc.stdin.write(json.dumps(request) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"d2pc sim stopped: {self.proc.stderr.read()}")
        return json.loads(line)

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def episode_here(sim, act, qpos, qvel, low, high):
    """(return, length) of one episode on our simulator from the given state."""
    obs = sim.ask({"qpos": list(map(float, qpos)), "qvel": list(map(float, qvel))})["obs"]
    total = 0.0
    for step in range(LIMIT):
        a = act(np.asarray(obs, dtype=np.float64))
        answer = sim.ask({"action": list(map(float, low + (a + 1.0) / 2.0 * (high - low)))})
        total += answer["reward"]
        obs = answer["obs"]
        if answer["terminated"]:
            return total, step + 1
    return total, LIMIT


def compare(run, binary, physics, episodes, seed):
    policy, act = load_policy(run)
    low, high = np.array(policy["action_low"]), np.array(policy["action_high"])
    env = gymnasium.make(policy["gym_id"])
    sim = Simulator(binary, policy["gym_id"], physics)
    rows = []
    for k in range(seed, seed + episodes):
        theirs, their_len, _, (qpos, qvel), head = episode(env, act, policy, k)
        ours, our_len = episode_here(sim, act, qpos, qvel, low, high)
        rows.append((ours, our_len, theirs, their_len, head))
    sim.close()
    env.close()
    ratios = [o / t if t != 0 else float("nan") for o, _, t, _, _ in rows]
    lengths = [r[3] for r in rows]
    full = sum(1 for n in lengths if n == LIMIT)
    if policy["gym_id"] in HEALTHY_Z:
        lo, hi = HEALTHY_Z[policy["gym_id"]]
        height = sum(1 for r in rows if r[3] < LIMIT and not lo < r[4][1] < hi)
        ended = f"{height} / {len(rows) - full - height} / {full}"
    else:
        ended = f"– / – / {full}"
    mean = lambda v: sum(v) / len(v)
    trained_on = policy.get("physics", "rapier")
    return (f"| {os.path.basename(os.path.normpath(run))} | {trained_on} | {physics} | {mean([r[0] for r in rows]):.1f} "
            f"| {mean([r[2] for r in rows]):.1f} | {statistics.median(ratios):.3f} | {min(ratios):.3f} "
            f"| {mean([r[1] for r in rows]):.0f} | {mean(lengths):.0f} | {ended} |")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("runs", nargs="+", help="run folders")
    parser.add_argument("--d2pc", required=True, help="path of the d2pc binary")
    parser.add_argument("--physics", default="native", choices=["native", "rapier"], help="our simulator's backend")
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0, help="first reset seed")
    args = parser.parse_args()
    print("| run | trained on | scored on | ours: mean return | MuJoCo: mean return | median return ratio | "
          "smallest ratio | ours: mean length | MuJoCo: mean length | MuJoCo ended by height / pitch / time limit |")
    print("| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |")
    for run in args.runs:
        print(compare(run, args.d2pc, args.physics, args.episodes, args.seed), flush=True)


if __name__ == "__main__":
    main()
