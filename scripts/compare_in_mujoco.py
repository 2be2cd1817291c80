#!/usr/bin/env python3
"""Each run's final policy on our simulator and in MuJoCo, side by side: a Markdown table of the
returns, the mean episode lengths, what ended the MuJoCo episodes and the mean forward speed there.

Runs `d2pc eval <run> --episodes N` (our simulator) and `eval_in_mujoco.evaluate` (Gymnasium's
MuJoCo task, seeds 0…N−1) for every run given. For the planar tasks an episode that
ends before the time limit is put down to the torso height when its last height is outside the
healthy range, else to the pitch (or, for the Hopper, the state bound).
Versions pinned in scripts/requirements.txt. Run: python scripts/compare_in_mujoco.py
--d2pc target/x86_64-unknown-linux-gnu/release/d2pc runs/hopper/hopper-* [--episodes 10]
"""

import argparse
import json
import os
import subprocess

from eval_in_mujoco import evaluate

# Gymnasium v5's healthy torso heights (open ranges) of the planar tasks.
HEALTHY_Z = {"Hopper-v5": (0.7, float("inf")), "Walker2d-v5": (0.8, 2.0)}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("runs", nargs="+", help="run folders")
    parser.add_argument("--d2pc", required=True, help="path of the d2pc binary")
    parser.add_argument("--episodes", type=int, default=10)
    args = parser.parse_args()
    print("| run | ours: return | ours: mean length | MuJoCo: return | MuJoCo: mean length "
          "| MuJoCo: ended by height / pitch / time limit | MuJoCo: mean x velocity |")
    print("| --- | ---: | ---: | ---: | ---: | --- | ---: |")
    for run in args.runs:
        ours = json.loads(subprocess.run([args.d2pc, "eval", run, "--episodes", str(args.episodes)],
                                         capture_output=True, text=True, check=True).stdout)
        theirs = evaluate(run, args.episodes)
        lengths = theirs["lengths"]
        full = sum(1 for n in lengths if n == 1000)
        if theirs["gym_id"] in HEALTHY_Z:
            low, high = HEALTHY_Z[theirs["gym_id"]]
            height = sum(1 for n, q in zip(lengths, theirs["last_qpos_head"]) if n < 1000 and not low < q[1] < high)
            ended = f"{height} / {len(lengths) - full - height} / {full}"
        else:
            ended = f"– / – / {full}"
        speeds = [v for v in theirs["mean_x_velocity"] if v is not None]
        speed = f"{sum(speeds) / len(speeds):.2f}" if speeds else "–"
        mean = lambda v: sum(v) / len(v)
        print(f"| {os.path.basename(os.path.normpath(run))} | {ours['mean']:.1f} | {mean(ours['lengths']):.0f} "
              f"| {theirs['mean']:.1f} | {mean(lengths):.0f} | {ended} | {speed} |")


if __name__ == "__main__":
    main()
