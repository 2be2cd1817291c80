#!/usr/bin/env python3
"""Each run's final policy on our simulator and in MuJoCo, from the same reset states, with a
noise floor and a statistical verdict.

For every run given and evaluation seed k = seed … seed+N−1 (N = --episodes, default 30):
Gymnasium's task is reset with seed k, and its reset state (qpos, qvel) starts three episodes of the
run's deterministic policy (`checkpoints/policy.json`, evaluated by `eval_in_mujoco.load_policy`):
  * MuJoCo: in Gymnasium's MuJoCo task, straight from `reset(seed=k)` (`eval_in_mujoco.episode`);
  * ours: in `d2pc sim --physics <backend>` after setting that same state;
  * perturbed MuJoCo (the noise floor): in Gymnasium's MuJoCo task again, after `reset(seed=k)`
    and then `set_state(qpos + δ, qvel)` with δ = --perturb (default 1e-12) added to every qpos
    entry (for a free joint this includes its quaternion, which MuJoCo normalises as it
    integrates); the first observation is the task's own `_get_obs()` of that state. These
    episodes show how far MuJoCo's own returns move when the start moves by a rounding error:
    the spread that chaos alone gives, against which our simulator is judged.

Prints, per run, a Markdown table of the episodes (returns, lengths, ratios) and a statistics
table: each mean return with its standard error SE = sample std (ddof 1) / √n; the ratio of means
to MuJoCo's; Welch's t of ours against MuJoCo and of perturbed MuJoCo against MuJoCo,
t = (m₁ − m₂) / √(SE₁² + SE₂²), with its Welch–Satterthwaite degrees of freedom
df = (SE₁² + SE₂²)² / (SE₁⁴/(n₁−1) + SE₂⁴/(n₂−1)). The episodes are
treated as independent samples (the test does not pair them by seed: chaos decorrelates the
paired episodes anyway). Then a one-line verdict, by this rule:

    behaves the same in MuJoCo  ⇔  |m_ours − m_MuJoCo| ≤ max(|m_perturbed − m_MuJoCo|, 2·SE_diff),
    SE_diff = √(SE_ours² + SE_MuJoCo²)

(our mean is no further from MuJoCo's than MuJoCo's own 1e-12-perturbed mean is, or than twice the
standard error of the difference of the two means); otherwise "does not behave the same in MuJoCo".
After all runs, one summary table row per run: both mean returns, the median and the smallest
per-episode return ratio (ours / MuJoCo), the mean episode lengths, and what ended the MuJoCo
episodes (for the planar tasks: the torso height, else the pitch or the Hopper's state bound, or
the time limit).

--json PATH writes all of it to PATH: per run its folder, per-episode returns and lengths of the
three, means, SEs, ratios, Welch t and df of both comparisons, the verdict; and the d2pc binary
(path and sha256), the backend, the number of episodes, the first seed, the perturbation, and the
gymnasium, mujoco and numpy versions. Non-finite numbers are written as null.

Versions pinned in scripts/requirements.txt. Run: python scripts/compare_in_mujoco.py
--d2pc target/x86_64-unknown-linux-gnu/release/d2pc runs/hopper/hopper-* [--episodes 30]
[--physics native|rapier] [--seed 0] [--perturb 1e-12] [--json results.json]
"""

import argparse
import datetime
import hashlib
import json
import math
import os
import statistics
import subprocess
import sys
import time

import gymnasium
import mujoco
import numpy as np

from eval_in_mujoco import episode, load_policy

# Gymnasium v5's healthy torso heights (open ranges) of the planar tasks.
HEALTHY_Z = {"Hopper-v5": (0.7, float("inf")), "Walker2d-v5": (0.8, 2.0)}
LIMIT = 1000
RULE = ("behaves the same in MuJoCo iff |mean_ours - mean_mujoco| <= max(|mean_perturbed - mean_mujoco|, "
        "2*SE_diff), SE_diff = sqrt(SE_ours^2 + SE_mujoco^2), SE = sample std (ddof 1) / sqrt(n)")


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


def episode_perturbed(env, act, policy, seed, shift):
    """(return, length) of one Gymnasium episode from `reset(seed)`'s state with `shift` added to
    every qpos entry (qvel as reset). With shift 0 it is `eval_in_mujoco.episode`'s episode."""
    low, high = np.array(policy["action_low"]), np.array(policy["action_high"])
    env.reset(seed=seed)
    task = env.unwrapped
    task.set_state(task.data.qpos.copy() + shift, task.data.qvel.copy())
    obs = task._get_obs()
    total, steps, done = 0.0, 0, False
    while not done:
        a = act(np.asarray(obs, dtype=np.float64))
        obs, reward, terminated, truncated, _ = env.step(low + (a + 1.0) / 2.0 * (high - low))
        total += reward
        steps += 1
        done = terminated or truncated
    return total, steps


# ---- statistics (plain Python / NumPy) ----

def mean_se(values):
    """(mean, standard error = sample std with ddof 1 / √n); SE is NaN for fewer than 2 values."""
    v = np.asarray(values, dtype=np.float64)
    m = float(v.mean())
    se = float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else float("nan")
    return m, se


def welch(a, b):
    """Welch's t of mean(a) − mean(b) and its Welch–Satterthwaite degrees of freedom."""
    (ma, sa), (mb, sb) = mean_se(a), mean_se(b)
    va, vb = sa * sa, sb * sb
    var = va + vb
    if var == 0.0:  # both samples constant: t is 0 for equal means, else infinite
        t = 0.0 if ma == mb else math.copysign(float("inf"), ma - mb)
        return t, float("nan")
    t = (ma - mb) / math.sqrt(var)
    df = var * var / (va * va / (len(a) - 1) + vb * vb / (len(b) - 1))
    return t, df


# ---- one run ----

def compare(run, binary, physics, episodes, seed, shift):
    """All episodes and statistics of one run, as a dict (what --json writes for it)."""
    started = time.monotonic()
    policy, act = load_policy(run)
    low, high = np.array(policy["action_low"]), np.array(policy["action_high"])
    env = gymnasium.make(policy["gym_id"])
    sim = Simulator(binary, policy["gym_id"], physics)
    seeds, ours, our_len, theirs, their_len, pert, pert_len, heads = [], [], [], [], [], [], [], []
    for k in range(seed, seed + episodes):
        t_ret, t_len, _, (qpos, qvel), head = episode(env, act, policy, k)
        o_ret, o_len = episode_here(sim, act, qpos, qvel, low, high)
        p_ret, p_len = episode_perturbed(env, act, policy, k, shift)
        seeds.append(k)
        ours.append(float(o_ret)); our_len.append(o_len)
        theirs.append(float(t_ret)); their_len.append(t_len)
        pert.append(float(p_ret)); pert_len.append(p_len)
        heads.append(head)
        print(f"  {os.path.basename(os.path.normpath(run))} seed {k}: ours {o_ret:.1f} ({o_len}), MuJoCo {t_ret:.1f} "
              f"({t_len}), perturbed {p_ret:.1f} ({p_len})", file=sys.stderr, flush=True)
    sim.close()
    env.close()

    (m_o, se_o), (m_t, se_t), (m_p, se_p) = mean_se(ours), mean_se(theirs), mean_se(pert)
    t_o, df_o = welch(ours, theirs)
    t_p, df_p = welch(pert, theirs)
    diff, diff_p = abs(m_o - m_t), abs(m_p - m_t)
    se_diff = math.sqrt(se_o * se_o + se_t * se_t)
    threshold = max(diff_p, 2.0 * se_diff)
    same = bool(diff <= threshold)
    ratio = lambda a, b: a / b if b != 0 else float("nan")
    ratios = [ratio(o, t) for o, t in zip(ours, theirs)]

    # What ended the MuJoCo episodes (summary table).
    full = sum(1 for n in their_len if n == LIMIT)
    if policy["gym_id"] in HEALTHY_Z:
        lo, hi = HEALTHY_Z[policy["gym_id"]]
        height = sum(1 for n, h in zip(their_len, heads) if n < LIMIT and not lo < h[1] < hi)
        ended = {"height": height, "pitch_or_state": len(seeds) - full - height, "time_limit": full}
    else:
        ended = {"height": None, "pitch_or_state": None, "time_limit": full}

    return {
        "run": os.path.abspath(run), "gym_id": policy["gym_id"], "algo": policy.get("algo"),
        "step": policy.get("step"), "trained_on": policy.get("physics", "rapier"), "scored_on": physics,
        "seeds": seeds,
        "returns": {"ours": ours, "mujoco": theirs, "mujoco_perturbed": pert},
        "lengths": {"ours": our_len, "mujoco": their_len, "mujoco_perturbed": pert_len},
        "mujoco_last_qpos_head": heads,
        "mean": {"ours": m_o, "mujoco": m_t, "mujoco_perturbed": m_p},
        "se": {"ours": se_o, "mujoco": se_t, "mujoco_perturbed": se_p},
        "ratio_of_means": {"ours_over_mujoco": ratio(m_o, m_t), "perturbed_over_mujoco": ratio(m_p, m_t)},
        "per_episode_ratio_ours_over_mujoco": {"median": statistics.median(ratios), "min": min(ratios)},
        "welch": {"ours_vs_mujoco": {"t": t_o, "df": df_o}, "perturbed_vs_mujoco": {"t": t_p, "df": df_p}},
        "verdict": {"same": same,
                    "text": "behaves the same in MuJoCo" if same else "does not behave the same in MuJoCo",
                    "abs_diff_ours": diff, "abs_diff_perturbed": diff_p, "se_diff": se_diff,
                    "threshold": threshold, "rule": RULE},
        "mujoco_ended": ended,
        "wall_seconds": time.monotonic() - started,
    }


# ---- output ----

def fmt(x, digits=2):
    return "–" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def print_statistics(r, shift, ours, ours_label, mujoco_label):
    """The table of means ± SE, ratios of means and Welch's t, for the side keyed `ours` (its
    label `ours_label`), MuJoCo and MuJoCo's noise floor."""
    M, S, W, Q = r["mean"], r["se"], r["welch"], r["ratio_of_means"]
    print("\n| | mean return ± SE | ratio of means to MuJoCo | Welch t vs MuJoCo | Welch df |")
    print("| --- | ---: | ---: | ---: | ---: |")
    print(f"| {mujoco_label} | {M['mujoco']:.1f} ± {fmt(S['mujoco'], 1)} | 1 | – | – |")
    for key, label in ((ours, ours_label), ("mujoco_perturbed", f"MuJoCo, qpos + {shift:g} (noise floor)")):
        side = "perturbed" if key == "mujoco_perturbed" else key
        w = W[f"{side}_vs_mujoco"]
        print(f"| {label} | {M[key]:.1f} ± {fmt(S[key], 1)} | {fmt(Q[f'{side}_over_mujoco'], 3)} "
              f"| {fmt(w['t'], 3)} | {fmt(w['df'], 1)} |")


def print_run(r, shift):
    name = os.path.basename(os.path.normpath(r["run"]))
    R, L = r["returns"], r["lengths"]
    print(f"\n### {name} ({r['gym_id']}, {r['algo']}, step {r['step']}, trained on {r['trained_on']}, "
          f"scored on {r['scored_on']}): {len(r['seeds'])} episodes\n")
    print(f"| seed | ours: return | ours: length | MuJoCo: return | MuJoCo: length | MuJoCo qpos+{shift:g}: return "
          f"| MuJoCo qpos+{shift:g}: length | ours / MuJoCo | perturbed / MuJoCo |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for i, k in enumerate(r["seeds"]):
        o, t, p = R["ours"][i], R["mujoco"][i], R["mujoco_perturbed"][i]
        print(f"| {k} | {o:.1f} | {L['ours'][i]} | {t:.1f} | {L['mujoco'][i]} | {p:.1f} | {L['mujoco_perturbed'][i]} "
              f"| {fmt(o / t if t else float('nan'), 3)} | {fmt(p / t if t else float('nan'), 3)} |")
    print_statistics(r, shift, "ours", "ours (d2pc sim)", "MuJoCo")
    v = r["verdict"]
    print(f"\nVerdict: {name} {v['text']}: |mean_ours − mean_MuJoCo| = {v['abs_diff_ours']:.1f} "
          f"{'≤' if v['same'] else '>'} max(|mean_perturbed − mean_MuJoCo| = {v['abs_diff_perturbed']:.1f}, "
          f"2·SE_diff = {fmt(2 * v['se_diff'], 1)}) = {fmt(v['threshold'], 1)}")
    print(f"Rule: {RULE}. ({r['wall_seconds']:.0f} s)", flush=True)


def summary_row(r):
    e = r["mujoco_ended"]
    ended = (f"{e['height']} / {e['pitch_or_state']} / {e['time_limit']}" if e["height"] is not None
             else f"– / – / {e['time_limit']}")
    mean = lambda v: sum(v) / len(v)
    q = r["per_episode_ratio_ours_over_mujoco"]
    return (f"| {os.path.basename(os.path.normpath(r['run']))} | {r['trained_on']} | {r['scored_on']} "
            f"| {r['mean']['ours']:.1f} | {r['mean']['mujoco']:.1f} | {q['median']:.3f} | {q['min']:.3f} "
            f"| {mean(r['lengths']['ours']):.0f} | {mean(r['lengths']['mujoco']):.0f} | {ended} |")


def finite(x):
    """x with every non-finite float replaced by None (strict JSON)."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [finite(v) for v in x]
    return x


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", help="run folders")
    parser.add_argument("--d2pc", required=True, help="path of the d2pc binary")
    parser.add_argument("--physics", default="native", choices=["native", "rapier"], help="our simulator's backend")
    parser.add_argument("--episodes", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0, help="first reset seed")
    parser.add_argument("--perturb", type=float, default=1e-12,
                        help="added to every reset qpos entry for the MuJoCo noise-floor episodes")
    parser.add_argument("--json", metavar="PATH", help="also write every number to this JSON file")
    args = parser.parse_args()
    if args.episodes < 2:
        parser.error("--episodes must be at least 2 (standard errors)")
    started = time.monotonic()
    results = []
    for run in args.runs:
        results.append(compare(run, args.d2pc, args.physics, args.episodes, args.seed, args.perturb))
        print_run(results[-1], args.perturb)
    print("\n| run | trained on | scored on | ours: mean return | MuJoCo: mean return | median return ratio | "
          "smallest ratio | ours: mean length | MuJoCo: mean length | MuJoCo ended by height / pitch / time limit |")
    print("| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |")
    for r in results:
        print(summary_row(r))
    total = time.monotonic() - started
    print(f"\n{len(results)} run(s), {args.episodes} episodes each, {total:.0f} s", flush=True)
    if args.json:
        out = {
            "d2pc": os.path.abspath(args.d2pc), "d2pc_sha256": sha256(args.d2pc), "physics": args.physics,
            "episodes": args.episodes, "first_seed": args.seed,
            "perturbation": {"qpos_shift": args.perturb,
                             "what": "added to every qpos entry of Gymnasium's reset(seed) state, qvel unchanged, "
                                     "for the MuJoCo noise-floor episodes"},
            "verdict_rule": RULE,
            "welch": "t = (m1 - m2) / sqrt(SE1^2 + SE2^2), Welch-Satterthwaite df, two-sided Student-t p",
            "gymnasium_version": gymnasium.__version__, "mujoco_version": mujoco.__version__,
            "numpy_version": np.__version__, "python_version": sys.version.split()[0],
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "wall_seconds": total,
            "runs": results,
        }
        with open(args.json, "w") as f:
            json.dump(finite(out), f, indent=2, allow_nan=False)
            f.write("\n")


if __name__ == "__main__":
    main()
