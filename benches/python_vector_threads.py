#!/usr/bin/env python3
"""Steps per second of `d2pc.make_vec` with its threads, when the caller works between steps.

A training loop runs its policy between two steps of its vector environment. A busy wait of
--gaps-ms milliseconds stands in for that work; only the `step` calls are timed (a vector step of
N environments counts N). With a gap of 0 the steps are back to back, as in
benches/python_env_speed.py. Each line times --seconds of stepping after 30 warm-up steps, for
every task, N, thread count and gap, in this order.

Needs only the d2pc package and NumPy. To compare two builds of the package, run this script
once per build (PYTHONPATH=<a folder with the other build> puts it first), alternating.
Run: taskset -c 0,1 python benches/python_vector_threads.py [--tasks Ant-v5] [--num-envs 8,64]
     [--threads 1,2] [--gaps-ms 0,2] [--seconds 1.5]
"""

import argparse
import time

import numpy as np

import d2pc


def steps_per_second(task, num_envs, threads, gap_s, seconds):
    """Environment steps per second of the `step` calls alone, and milliseconds per call."""
    envs = d2pc.make_vec(task, num_envs=num_envs, threads=threads)
    envs.reset(seed=0)
    space = envs.single_action_space
    actions = np.random.default_rng(0).uniform(space.low, space.high, size=(200, num_envs, space.shape[0]))
    for i in range(30):
        envs.step(actions[i % len(actions)])
    calls, stepping, start = 0, 0.0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        gap_start = time.perf_counter()
        while time.perf_counter() - gap_start < gap_s:
            pass
        step_start = time.perf_counter()
        envs.step(actions[calls % len(actions)])
        stepping += time.perf_counter() - step_start
        calls += 1
    envs.close()
    return calls * num_envs / stepping, stepping / calls * 1e3


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default="Ant-v5,Humanoid-v5")
    parser.add_argument("--num-envs", default="8,64")
    parser.add_argument("--threads", default="1,2")
    parser.add_argument("--gaps-ms", default="0,2")
    parser.add_argument("--seconds", type=float, default=1.5)
    args = parser.parse_args()
    print(f"d2pc from {d2pc.__file__}")
    print("| task | N | threads | gap ms | steps/s | ms per step |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for task in args.tasks.split(","):
        for num_envs in map(int, args.num_envs.split(",")):
            for threads in map(int, args.threads.split(",")):
                for gap_ms in map(float, args.gaps_ms.split(",")):
                    rate, ms = steps_per_second(task, num_envs, threads, gap_ms * 1e-3, args.seconds)
                    print(f"| {task} | {num_envs} | {threads} | {gap_ms:g} | {rate:,.0f} | {ms:.3f} |", flush=True)


if __name__ == "__main__":
    main()
