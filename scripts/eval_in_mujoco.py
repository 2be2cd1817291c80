#!/usr/bin/env python3
"""Score a policy trained by `d2pc train` in Gymnasium's MuJoCo task itself.

Reads `<run dir>/checkpoints/policy.json` and `policy.safetensors` (parsed with numpy alone: an
8-byte little-endian header length, a JSON header, then the raw little-endian f32 data), runs the
deterministic policy in `gymnasium.make(<gym_id>)` and prints one JSON line: the returns, and per
episode its length, its mean `x_velocity` and the first three coordinates of its last `qpos` (for
the planar tasks the torso's x, height and pitch: which healthy bound ended it).

Every policy kind an agent exports is read (`PolicyKind` in learn/src/algos/portable.rs says what
each means; an algorithm with a new kind adds it there and in `make_policy` here), from the files of
any d2pc version so far.

Usage: python scripts/eval_in_mujoco.py <run dir> [--episodes 10] [--seed 0]
Versions pinned in scripts/requirements.txt.
"""

import argparse
import json
import os
import struct

import gymnasium
import numpy as np


def load_safetensors(path):
    with open(path, "rb") as f:
        raw = f.read()
    (n,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8 : 8 + n])
    data = raw[8 + n :]
    tensors = {}
    for name, info in header.items():
        if name == "__metadata__":
            continue
        assert info["dtype"] == "F32", f"{name}: dtype {info['dtype']}"
        lo, hi = info["data_offsets"]
        tensors[name] = np.frombuffer(data[lo:hi], dtype="<f4").reshape(info["shape"]).astype(np.float64)
    return tensors


ACTIVATIONS = {"relu": lambda x: np.maximum(x, 0.0), "tanh": np.tanh, "identity": lambda x: x}


def mlp(tensors, name, spec):
    layers = len(spec["sizes"]) - 1
    hidden, output = ACTIVATIONS[spec["hidden_activation"]], ACTIVATIONS[spec["output_activation"]]

    def forward(x):
        for l in range(layers):
            x = tensors[f"{name}.{l}.weight"] @ x + tensors[f"{name}.{l}.bias"]
            x = output(x) if l == layers - 1 else hidden(x)
        return x

    return forward


def make_policy(policy, tensors):
    nets = {name: mlp(tensors, name, spec) for name, spec in policy["networks"].items()}
    kind, n = policy["kind"], policy.get("n_bins")
    centres = None if n is None else -1.0 + (2.0 * np.arange(n) + 1.0) / n

    def greedy(values):
        return centres[np.argmax(values.reshape(-1, n), axis=1)]

    if kind == "argmax_bins":
        net = nets.get("policy") or nets["qd"]
        return lambda obs: greedy(net(obs))
    if kind == "qpc_mixture":
        beta = policy["beta"]
        return lambda obs: np.clip(beta * greedy(nets["qd"](obs)) + (1 - beta) * nets["actor"](obs), -1, 1)
    if kind == "tanh_actor":
        return lambda obs: nets["actor"](obs)
    if kind == "sac_mean":
        return lambda obs: np.tanh(nets["actor"](obs)[: len(policy["action_low"])])
    raise ValueError(f"unknown policy kind {kind}")


def load_policy(run):
    """The run's portable policy: (policy.json as a dict, the acting function obs -> a in [-1, 1]^M)."""
    ck = os.path.join(run, "checkpoints")
    with open(os.path.join(ck, "policy.json")) as f:
        policy = json.load(f)
    return policy, make_policy(policy, load_safetensors(os.path.join(ck, policy["weights"])))


def episode(env, act, policy, seed):
    """One Gymnasium episode of the deterministic policy from `reset(seed)`: its return, length,
    the `x_velocity` of each step (when the task reports it), the reset state (qpos, qvel) and the
    head of the last `qpos`."""
    low, high = np.array(policy["action_low"]), np.array(policy["action_high"])
    obs, _ = env.reset(seed=seed)
    start = (env.unwrapped.data.qpos.copy(), env.unwrapped.data.qvel.copy())
    total, steps, done, vx = 0.0, 0, False, []
    while not done:
        a = act(np.asarray(obs, dtype=np.float64))
        obs, reward, terminated, truncated, info = env.step(low + (a + 1.0) / 2.0 * (high - low))
        total += reward
        steps += 1
        if "x_velocity" in info:
            vx.append(info["x_velocity"])
        done = terminated or truncated
    return total, steps, vx, start, [round(float(q), 4) for q in env.unwrapped.data.qpos[:3]]


def evaluate(run, episodes=10, seed=0):
    """The run's final deterministic policy over `episodes` MuJoCo episodes (seeds seed, seed+1, …):
    returns, and per episode its length, mean `x_velocity` and the head of its last `qpos`."""
    policy, act = load_policy(run)
    env = gymnasium.make(policy["gym_id"])
    returns, lengths, speeds, last_qpos = [], [], [], []
    for k in range(episodes):
        total, steps, vx, _, head = episode(env, act, policy, seed + k)
        returns.append(total)
        lengths.append(steps)
        speeds.append(float(np.mean(vx)) if vx else None)  # None: the task reports no x_velocity
        # Where the episode ended: the first three coordinates (the planar root's x, z, pitch).
        last_qpos.append(head)
    return {"gym_id": policy["gym_id"], "algo": policy["algo"], "step": policy["step"], "mean": float(np.mean(returns)),
            "std": float(np.std(returns)), "returns": returns, "lengths": lengths,
            "mean_x_velocity": speeds, "last_qpos_head": last_qpos}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("run")
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(json.dumps(evaluate(args.run, args.episodes, args.seed)))

if __name__ == "__main__":
    main()
