#!/usr/bin/env python3
"""Stable-Baselines3's SAC trained on the d2pc package's `d2pc/Hopper-v5` (no MuJoCo in the
loop), then its final deterministic policy scored in `d2pc/Hopper-v5` and in Gymnasium's own
MuJoCo `Hopper-v5` from the same reset states, with MuJoCo's noise floor and the verdict of
scripts/compare_in_mujoco.py. A benchmark, not a test: it trains for minutes.

Training: SB3's SAC with its defaults except 256-256 networks, batch 256 and `--warmup-steps`
uniform random actions (`learning_starts`), one update per environment step, `--seed`, on
`gymnasium.make("d2pc/<id>")` (native backend), torch on `--threads` threads (default 1). Every
`--log-every` steps it prints the steps so far, the wall time, the rate and the mean return of
the last 10 training episodes.

Scoring: for the reset seeds k = --eval-seed … --eval-seed+N−1 (N = --episodes, default 30),
three episodes of `model.predict(obs, deterministic=True)`, up to Gymnasium's 1000-step limit:
  * d2pc: `gymnasium.make("d2pc/<id>")` from `reset(seed=k)`;
  * MuJoCo: `gymnasium.make("<id>")` from `reset(seed=k)` (the same reset state: the package's
    resets are Gymnasium's bit for bit, docs/PYTHON.md);
  * perturbed MuJoCo (the noise floor): MuJoCo again, after `reset(seed=k)` and
    `set_state(qpos + δ, qvel)`, δ = --perturb (default 1e-12) on every qpos entry; the first
    observation is the task's `_get_obs()` of that state.
The statistics are compare_in_mujoco.py's (imported from it): mean ± SE (sample std, ddof 1, /
√n), ratios of means to MuJoCo's, Welch's t and Welch–Satterthwaite df of d2pc against MuJoCo
and of perturbed MuJoCo against MuJoCo, and its verdict rule (`RULE`):
same ⇔ |m_d2pc − m_MuJoCo| ≤ max(|m_perturbed − m_MuJoCo|, 2·SE_diff).

How long the trajectories stay together: per episode, the largest |observation difference| (all
entries) against MuJoCo's episode at each step over the steps both episodes have, for d2pc and
for perturbed MuJoCo; printed as its value at the reset and at steps 1, 10, 50, 100, 200, and the
horizon at 1e-9, 1e-6 and 1e-3: how many steps from the reset every step stays within it.

--json PATH writes every figure, the per-episode returns, lengths and differences, and the
versions. --save PATH keeps the trained model (SB3's zip); --load PATH scores such a model
without training. Versions pinned in
benches/requirements-sb3.txt; the package from `RUSTFLAGS= pip install ./python`. Run:
nice -n 5 python scripts/sb3_on_d2pc.py --steps 50000 --warmup-steps 5000 --seed 0 --save sac.zip --json sac.json
"""

import argparse
import datetime
import json
import math
import os
import subprocess
import sys
import time

import gymnasium
import mujoco
import numpy as np
import stable_baselines3
import torch
from stable_baselines3 import SAC

import d2pc
from compare_in_mujoco import RULE, finite, mean_se, print_statistics, sha256, welch

CHECKPOINTS = (0, 1, 10, 50, 100, 200)  # steps at which the observation difference is printed
THRESHOLDS = (1e-9, 1e-6, 1e-3)


def train(args):
    """SB3's SAC trained on d2pc's task: (the model, its wall seconds, the log rows)."""
    env = gymnasium.make(f"d2pc/{args.env}")
    model = SAC("MlpPolicy", env, batch_size=256, learning_starts=args.warmup_steps,
                policy_kwargs={"net_arch": [256, 256]}, seed=args.seed, device="cpu", verbose=0)
    start, log, done = time.perf_counter(), [], 0
    while done < args.steps:
        chunk = min(args.log_every, args.steps - done)
        model.learn(total_timesteps=chunk, reset_num_timesteps=False)
        done += chunk
        wall = time.perf_counter() - start
        recent = [e["r"] for e in list(model.ep_info_buffer)[-10:]]
        row = {"step": done, "wall_s": wall, "steps_per_s": done / wall,
               "train_return_last10": float(np.mean(recent)) if recent else None}
        log.append(row)
        print(f"  step {done}: {wall:.0f} s, {done / wall:.1f} steps/s, last 10 training episodes "
              f"{fmt(row['train_return_last10'])}", file=sys.stderr, flush=True)
    env.close()
    return model, time.perf_counter() - start, log


def episode(env, model, seed, shift=0.0):
    """(return, length, observations from the reset on) of the deterministic policy from
    `reset(seed)`'s state, with `shift` added to every qpos entry when it is not 0."""
    obs, _ = env.reset(seed=seed)
    if shift:
        task = env.unwrapped
        task.set_state(task.data.qpos.copy() + shift, task.data.qvel.copy())
        obs = task._get_obs()
    seen, total, done = [obs], 0.0, False
    while not done:
        action, _ = model.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, _ = env.step(action)
        seen.append(obs)
        total += float(reward)
        done = terminated or truncated
    return total, len(seen) - 1, np.array(seen)


def apart(a, b):
    """The largest |a − b| at each step both trajectories have, and the horizons: for each
    threshold, how many steps after the reset stay within it (from the reset on)."""
    n = min(len(a), len(b))
    gap = np.abs(a[:n] - b[:n]).max(axis=1)
    horizons = {}
    for th in THRESHOLDS:
        over = np.nonzero(gap > th)[0]
        horizons[f"{th:g}"] = int(over[0]) - 1 if len(over) else n - 1  # -1: apart at the reset already
    return {"max_abs_obs_diff": [float(g) for g in gap], "at": {str(k): float(gap[k]) for k in CHECKPOINTS if k < n},
            "horizon": horizons, "common_steps": n - 1}


def verdict(ours, theirs, pert):
    """compare_in_mujoco.py's statistics and verdict of d2pc's returns against MuJoCo's."""
    (m_o, se_o), (m_t, se_t), (m_p, se_p) = mean_se(ours), mean_se(theirs), mean_se(pert)
    (t_o, df_o), (t_p, df_p) = welch(ours, theirs), welch(pert, theirs)
    diff, diff_p = abs(m_o - m_t), abs(m_p - m_t)
    se_diff = math.sqrt(se_o * se_o + se_t * se_t)
    threshold = max(diff_p, 2.0 * se_diff)
    same = bool(diff <= threshold)
    ratio = lambda a, b: a / b if b != 0 else float("nan")
    return {
        "mean": {"d2pc": m_o, "mujoco": m_t, "mujoco_perturbed": m_p},
        "se": {"d2pc": se_o, "mujoco": se_t, "mujoco_perturbed": se_p},
        "ratio_of_means": {"d2pc_over_mujoco": ratio(m_o, m_t), "perturbed_over_mujoco": ratio(m_p, m_t)},
        "welch": {"d2pc_vs_mujoco": {"t": t_o, "df": df_o}, "perturbed_vs_mujoco": {"t": t_p, "df": df_p}},
        "verdict": {"same": same, "text": "scores the same in MuJoCo" if same else "does not score the same in MuJoCo",
                    "abs_diff_d2pc": diff, "abs_diff_perturbed": diff_p, "se_diff": se_diff,
                    "threshold": threshold, "rule": RULE},
    }


def score(model, args):
    """The three sets of episodes, their differences and statistics, as a dict."""
    ours_env, mj_env = gymnasium.make(f"d2pc/{args.env}"), gymnasium.make(args.env)
    started = time.perf_counter()
    rows = []
    for k in range(args.eval_seed, args.eval_seed + args.episodes):
        o_ret, o_len, o_obs = episode(ours_env, model, k)
        t_ret, t_len, t_obs = episode(mj_env, model, k)
        p_ret, p_len, p_obs = episode(mj_env, model, k, args.perturb)
        rows.append({"seed": k, "return": {"d2pc": o_ret, "mujoco": t_ret, "mujoco_perturbed": p_ret},
                     "length": {"d2pc": o_len, "mujoco": t_len, "mujoco_perturbed": p_len},
                     "apart": {"d2pc": apart(o_obs, t_obs), "mujoco_perturbed": apart(p_obs, t_obs)}})
        print(f"  seed {k}: d2pc {o_ret:.1f} ({o_len}), MuJoCo {t_ret:.1f} ({t_len}), perturbed {p_ret:.1f} "
              f"({p_len})", file=sys.stderr, flush=True)
    ours_env.close()
    mj_env.close()
    get = lambda who: [r["return"][who] for r in rows]
    out = verdict(get("d2pc"), get("mujoco"), get("mujoco_perturbed"))
    out["episodes"] = rows
    out["wall_s"] = time.perf_counter() - started
    return out


def fmt(x, digits=1):
    return "–" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def print_episodes(result, shift):
    """The per-episode table: returns, lengths, and how long each pair stays together."""
    th = [f"{t:g}" for t in THRESHOLDS]
    print(f"| seed | d2pc: return (length) | MuJoCo | MuJoCo qpos+{shift:g} | d2pc − MuJoCo: max abs obs diff at "
          f"steps {', '.join(map(str, CHECKPOINTS))} | horizon at {' / '.join(th)} | perturbed: horizon |")
    print("| ---: | ---: | ---: | ---: | --- | ---: | ---: |")
    for r in result["episodes"]:
        R, L, d, p = r["return"], r["length"], r["apart"]["d2pc"], r["apart"]["mujoco_perturbed"]
        at = ", ".join(f"{d['at'][str(k)]:.0e}" if str(k) in d["at"] else "–" for k in CHECKPOINTS)
        print(f"| {r['seed']} | {R['d2pc']:.1f} ({L['d2pc']}) | {R['mujoco']:.1f} ({L['mujoco']}) "
              f"| {R['mujoco_perturbed']:.1f} ({L['mujoco_perturbed']}) | {at} "
              f"| {' / '.join(str(d['horizon'][t]) for t in th)} | {' / '.join(str(p['horizon'][t]) for t in th)} |")


def print_summary(result, shift):
    """The statistics table, the horizons' medians and the verdict."""
    v = result["verdict"]
    print_statistics(result, shift, "d2pc", "d2pc `d2pc/Hopper-v5`", "MuJoCo `Hopper-v5`")
    for who in ("d2pc", "mujoco_perturbed"):
        med = [int(np.median([r["apart"][who]["horizon"][f"{t:g}"] for r in result["episodes"]])) for t in THRESHOLDS]
        print(f"\nMedian horizon against MuJoCo, {who}, at {' / '.join(f'{t:g}' for t in THRESHOLDS)}: "
              f"{' / '.join(map(str, med))} steps")
    print(f"\nVerdict: the policy {v['text']}: |mean_d2pc − mean_MuJoCo| = {v['abs_diff_d2pc']:.1f} "
          f"{'≤' if v['same'] else '>'} max(|mean_perturbed − mean_MuJoCo| = {v['abs_diff_perturbed']:.1f}, "
          f"2·SE_diff = {fmt(2 * v['se_diff'])}) = {fmt(v['threshold'])}")
    print(f"Rule: {RULE}.", flush=True)


def versions():
    """The packages' versions, the d2pc extension module's path and sha256 (what was built), and the
    commit checked out beside this script (which need not be what the package was built from)."""
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                          cwd=os.path.dirname(os.path.abspath(__file__)))
    native = d2pc._native.__file__
    return {"stable_baselines3": stable_baselines3.__version__, "torch": torch.__version__,
            "gymnasium": gymnasium.__version__, "mujoco": mujoco.__version__, "numpy": np.__version__,
            "d2pc": d2pc.__version__, "d2pc_native": native, "d2pc_native_sha256": sha256(native),
            "script_git_head": head.stdout.strip() or None, "python": sys.version.split()[0]}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="Hopper-v5", help="a Gymnasium id that d2pc registers as d2pc/<id>")
    parser.add_argument("--seed", type=int, default=0, help="SB3's seed (networks, replay, exploration)")
    parser.add_argument("--steps", type=int, default=30_000, help="training steps")
    parser.add_argument("--warmup-steps", type=int, default=5_000, help="learning_starts: uniform random actions")
    parser.add_argument("--log-every", type=int, default=2_000)
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--episodes", type=int, default=30, help="scoring episodes per environment")
    parser.add_argument("--eval-seed", type=int, default=0, help="first reset seed of the scoring episodes")
    parser.add_argument("--perturb", type=float, default=1e-12, help="added to every reset qpos entry (noise floor)")
    parser.add_argument("--save", metavar="PATH", help="save the trained model (SB3 zip) here")
    parser.add_argument("--load", metavar="PATH", help="score this saved model instead of training one")
    parser.add_argument("--json", metavar="PATH", help="write every figure to this JSON file")
    args = parser.parse_args()
    if args.episodes < 2:
        parser.error("--episodes must be at least 2 (standard errors)")
    torch.set_num_threads(args.threads)
    if args.load:
        model, train_wall, log = SAC.load(args.load, device="cpu"), None, None
        print(f"Loaded {args.load} (trained {model.num_timesteps} steps)\n", flush=True)
    else:
        model, train_wall, log = train(args)
        print(f"Trained SB3 SAC on d2pc/{args.env}: {args.steps} steps ({args.warmup_steps} warm-up), seed "
              f"{args.seed}, {train_wall:.0f} s ({args.steps / train_wall:.1f} steps/s)\n", flush=True)
    if args.save:
        model.save(args.save)
    result = score(model, args)
    print_episodes(result, args.perturb)
    print_summary(result, args.perturb)
    print(f"\nScoring: {args.episodes} episodes × 3, {result['wall_s']:.0f} s")
    if args.json:
        out = {"args": vars(args), "versions": versions(), "train": {"wall_s": train_wall, "log": log},
               "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"), **result}
        with open(args.json, "w") as f:
            json.dump(finite(out), f, indent=2, allow_nan=False)
            f.write("\n")


if __name__ == "__main__":
    main()
