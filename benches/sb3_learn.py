#!/usr/bin/env python3
"""A Stable-Baselines3 learning curve in MuJoCo itself, the reference for docs/RESULTS.md: SAC or
TD3 on Gymnasium's Hopper-v5 (or another v5 task) under the protocol of `d2pc train`.

Protocol: SB3's defaults for the algorithm except 256-256 networks, batch 256 and a warm-up of
`--warmup-steps` uniform random actions (`learning_starts`); one update per environment step;
every `--eval-every` steps, `--eval-episodes` episodes of the deterministic policy on a separate
environment. Writes `step,wall_s,eval_mean,eval_std` rows to `--out` (CSV) and prints each one.
Versions pinned in benches/requirements-sb3.txt. Run: python benches/sb3_learn.py --algo sac
--seed 0 --steps 100000 --out runs/sb3/hopper-sac-seed0.csv
"""

import argparse
import os
import time

import gymnasium
import numpy as np
import torch
from stable_baselines3 import SAC, TD3
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

ALGOS = {"sac": SAC, "td3": TD3}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--algo", choices=sorted(ALGOS), default="sac")
    parser.add_argument("--env", default="Hopper-v5", help="a Gymnasium id")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--warmup-steps", type=int, default=25_000)
    parser.add_argument("--eval-every", type=int, default=5_000)
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--out", required=True, help="CSV file to write")
    args = parser.parse_args()
    if args.steps % args.eval_every != 0:
        parser.error(f"--steps ({args.steps}) must be a multiple of --eval-every ({args.eval_every})")
    torch.set_num_threads(args.threads)
    env = gymnasium.make(args.env)
    eval_env = Monitor(gymnasium.make(args.env))  # returns of whole, unwrapped episodes
    eval_env.reset(seed=args.seed + 10_000)
    model = ALGOS[args.algo]("MlpPolicy", env, batch_size=256, learning_starts=args.warmup_steps,
                             policy_kwargs={"net_arch": [256, 256]}, seed=args.seed, device="cpu", verbose=0)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    start = time.perf_counter()
    with open(args.out, "w") as csv:
        csv.write("step,wall_s,eval_mean,eval_std\n")
        for step in range(args.eval_every, args.steps + 1, args.eval_every):
            model.learn(total_timesteps=args.eval_every, reset_num_timesteps=False)
            mean, std = evaluate_policy(model, eval_env, n_eval_episodes=args.eval_episodes, deterministic=True)
            row = f"{step},{time.perf_counter() - start:.1f},{mean:.3f},{std:.3f}"
            csv.write(row + "\n")
            csv.flush()
            print(row, flush=True)


if __name__ == "__main__":
    main()
