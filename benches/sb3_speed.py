#!/usr/bin/env python3
"""Stable-Baselines3's gradient updates per second for SAC, TD3 and DDPG at the sizes of
`d2pc bench update` (batch 256, 256-256 networks, Hopper-v5's 11 observations and 3 actions), for
the ratio against it.

Protocol: the agent's replay buffer is filled with 10 000 transitions from Gymnasium's Hopper-v5
under uniform random actions, then `model.train(gradient_steps, batch_size=256)` — SB3's own
update loop, the part that `learn()` calls once per environment step — is timed after 5 untimed
updates, on `torch.set_num_threads(k)` threads. Its `learn()` rate with one update per
environment step is measured too (`--with-learn`), the figure a user sees.
With `--d2pc <binary>` it runs `d2pc bench update` interleaved with its own measurement, algorithm
by algorithm for several rounds, and prints the README's ratio table (medians over the rounds).
Versions pinned in benches/requirements-sb3.txt. Run: python benches/sb3_speed.py [--updates N]
[--threads 1,2] [--d2pc target/x86_64-unknown-linux-gnu/release/d2pc --rounds 3]
"""

import argparse
import json
import statistics
import subprocess
import time

import gymnasium
import numpy as np
import torch
from stable_baselines3 import DDPG, SAC, TD3

ALGOS = {"sac": SAC, "td3": TD3, "ddpg": DDPG}
FILL = 10_000


def make_agent(algo, env):
    """The algorithm with SB3's defaults except the sizes `d2pc bench update` uses."""
    return ALGOS[algo]("MlpPolicy", env, batch_size=256, learning_starts=0, train_freq=1, gradient_steps=1,
                       policy_kwargs={"net_arch": [256, 256]}, seed=0, device="cpu", verbose=0)


def fill_buffer(agent, env):
    """`FILL` random-action transitions of the task in the agent's replay buffer."""
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    low, high = env.action_space.low, env.action_space.high
    for _ in range(FILL):
        action = rng.uniform(low, high).astype(np.float32)
        next_obs, reward, terminated, truncated, _ = env.step(action)
        agent.replay_buffer.add(obs[None], next_obs[None], action[None], np.array([reward]),
                                np.array([terminated]), [{}])
        obs = env.reset()[0] if terminated or truncated else next_obs


def updates_per_s(algo, threads, updates):
    """SB3's `train()` rate on a filled buffer."""
    torch.set_num_threads(threads)
    env = gymnasium.make("Hopper-v5")
    agent = make_agent(algo, env)
    agent._setup_learn(total_timesteps=1)  # the logger that train() records into
    fill_buffer(agent, env)
    agent.train(gradient_steps=5, batch_size=256)
    start = time.perf_counter()
    agent.train(gradient_steps=updates, batch_size=256)
    return updates / (time.perf_counter() - start)


def learn_steps_per_s(algo, threads, steps):
    """SB3's `learn()` rate: one environment step and one update per step, after a
    1000-step warm-up that is not timed."""
    torch.set_num_threads(threads)
    env = gymnasium.make("Hopper-v5")
    agent = make_agent(algo, env)
    agent.learning_starts = 1000
    agent.learn(total_timesteps=1000 + 5)
    start = time.perf_counter()
    agent.learn(total_timesteps=steps, reset_num_timesteps=False)
    return steps / (time.perf_counter() - start)


def d2pc_rate(binary, algo, threads, updates):
    """One `d2pc bench update` figure."""
    cmd = [binary, "bench", "update", "--algo", algo, "--env", "hopper", "--threads", str(threads),
           "--updates", str(updates)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])["updates_per_s"]


def table(binary, algos, threads, updates, rounds):
    """Both sides interleaved, `rounds` times; a Markdown table of the median rates and of the
    median of the per-round ratios (the machine's speed drifts between rounds)."""
    rows = {(a, k): [] for a in algos for k in threads}
    for _ in range(rounds):
        for a in algos:
            for k in threads:
                ours = d2pc_rate(binary, a, k, updates)
                theirs = updates_per_s(a, k, updates)
                rows[(a, k)].append((ours, theirs))
    med = statistics.median
    print(f"Gradient updates per second on Hopper-v5's sizes (median of {rounds} interleaved rounds; "
          "ratio: median of the rounds' ratios)\n")
    print("| algo | threads | d2pc updates/s | SB3 updates/s | ratio |\n| --- | ---: | ---: | ---: | ---: |")
    for (a, k), r in rows.items():
        print(f"| {a} | {k} | {med(x[0] for x in r):.1f} | {med(x[1] for x in r):.1f} | "
              f"{med(x[0] / x[1] for x in r):.2f}× |")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--algos", default="sac,td3,ddpg", help="comma-separated: sac, td3, ddpg")
    parser.add_argument("--threads", default="1,2", help="comma-separated torch thread counts")
    parser.add_argument("--updates", type=int, default=200, help="timed updates per measurement")
    parser.add_argument("--with-learn", type=int, default=0, metavar="STEPS",
                        help="also time learn() over this many environment steps")
    parser.add_argument("--d2pc", help="path of the d2pc binary: measure both sides interleaved and print the ratio table")
    parser.add_argument("--rounds", type=int, default=3, help="with --d2pc: interleaved rounds")
    args = parser.parse_args()
    algos = args.algos.split(",")
    threads = [int(k) for k in args.threads.split(",")]
    unknown = [a for a in algos if a not in ALGOS]
    if unknown:
        parser.error(f"unknown algorithm(s) {unknown}; expected some of {sorted(ALGOS)}")
    if args.d2pc:
        table(args.d2pc, algos, threads, args.updates, args.rounds)
        return
    for a in algos:
        for k in threads:
            line = {"algo": a, "task": "hopper", "threads": k, "updates_per_s": round(updates_per_s(a, k, args.updates), 1)}
            if args.with_learn:
                line["learn_steps_per_s"] = round(learn_steps_per_s(a, k, args.with_learn), 1)
            print(json.dumps(line))


if __name__ == "__main__":
    main()
