#!/usr/bin/env python3
"""Write the golden MuJoCo reference data that the Rust tests compare against.

For each of the six tasks, writes `tests/golden/<task>.json` with
  * `model`: MuJoCo's compiled model facts (body masses, inertias and inertial frames, joint axes,
    ranges, damping, armature, stiffness, actuator gears and control ranges, timestep, frame skip);
  * `states`: states visited by MuJoCo rollouts with uniform random actions that ignore termination
    (so falls and contacts are included), several seeds, subsampled; for each state the action
    applied next, the rollout's `qacc_warmstart` there (the warm start its next `mj_step` used:
    part of MuJoCo's state for the iterative solvers), MuJoCo's kinematic quantities after
    `mj_forward` at that state (xpos, xquat, xipos, subtree_com, cinert, cvel, site_xpos,
    qfrc_actuator for that action), and the state after one control step (`frame_skip` calls of
    `mj_step`) from it, starting from freshly reset data with that state, warm start and action, so
    the result is the rollout's own next state and depends on those alone (`mj_forward` leaves
    `qacc_warmstart` as it is; `mj_step` sets it at its end).

  * `env_steps`: steps of Gymnasium's v5 task (`env.unwrapped`, random actions, termination ignored
    where the task allows it), each with the state before (and the `qacc_warmstart` its step
    starts from) and after, the action, what `step`
    returned, and the observation, reward terms and health recomputed by Gymnasium's own functions
    at the recorded states after `set_state` (+ `mj_rnePostConstraint` for the contact forces), the
    reference the Rust task functions are compared with (the returned observation lags the state
    slightly under RK4: docs/TASKS.md#derived-quantities-lag).

  * for the native physics backend: MuJoCo's constants `body_invweight0` and `dof_invweight0`, and
    at every recorded state (fresh data, the state and its warm start set, ctrl = the action,
    `mj_forward` + `mj_rnePostConstraint`) the contacts (geom pair, dist, pos, frame, includemargin, dim), the
    number of constraint rows by type and the rows themselves (`efc`: kind, dense Jacobian,
    efc_pos, efc_R, efc_aref, efc_force), qacc, qfrc_bias, qfrc_constraint and cfrc_ext;
  * `episodes`: for reset seeds 0-4 of Gymnasium's v5 task, the reset state and observation, the
    zero-action episode (length, return, with termination) and a random-action rollout (actions
    `default_rng(seed + 1000).uniform`, rounded to 6 significant digits before they are applied;
    up to 1000 steps with termination switched off where the task allows it; per-step rewards and
    the step at which the terminating task would have ended), and MuJoCo's own chaos floor on it:
    with qpos moved by 1e-15·N(0, 1), how many steps the per-step rewards stay within 1e-6, and
    the return then;
  * `capsule_pairs.json`: MuJoCo's contacts between two capsules in 600 random poses, a third of
    them nearly parallel (the capsule–capsule collider's two-contact branch);
  * for the converter's test-only model variants (`tests/golden/models/`, e.g. a Hopper with
    friction loss on every joint): the model facts and the recorded states only;
  * `saturated`: from the seed-0 reset state, 10 000 control steps each of all-+1, all-−1 and
    alternating (+1, −1 every step) actions with termination off, and the lowest point any
    floor-colliding geom reached (m, measured after every control step at the final state); five
    runs each, the first from the reset state itself and four from it moved by 1e-15·N(0, 1), and
    where those five spread (round-off alone moves the statistic: the alternating pattern on
    Walker2d and HalfCheetah) 20 more, so that a median can be compared with a known error.

Versions are pinned in `scripts/requirements.txt`. Run from the repository root:
    python scripts/mujoco_reference.py                    # everything
    python scripts/mujoco_reference.py --saturated-only   # only `saturated`, the rest kept as it is
"""

import json
import os
import sys

import gymnasium
import mujoco
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ASSETS = os.path.join(os.path.dirname(gymnasium.__file__), "envs", "mujoco", "assets")
OUT = os.path.join(ROOT, "tests", "golden")

# task -> (XML, frame skip, reset noise scale, Gaussian qvel noise)
TASKS = {
    "hopper": ("hopper.xml", 4, 0.005, False),
    "walker2d": ("walker2d_v5.xml", 4, 0.005, False),
    "half_cheetah": ("half_cheetah.xml", 5, 0.1, True),
    "ant": ("ant.xml", 5, 0.1, True),
    "humanoid": ("humanoid.xml", 5, 0.01, False),
    "inverted_double_pendulum": ("inverted_double_pendulum.xml", 5, 0.1, True),
}
SEEDS = [0, 1, 2]
STEPS = 500  # control steps per rollout
EVERY = 10  # keep every EVERY-th state: 3 seeds x 50 = 150 states per task


def r(a, digits=12):
    """Rounded list (JSON stays small; 12 significant digits is far below every tolerance)."""
    return [float(f"{x:.{digits}g}") for x in np.asarray(a, dtype=float).ravel()]


def model_facts(m, frame_skip):
    bodies = []
    for b in range(m.nbody):
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, m.body_iquat[b])
        rot = rot.reshape(3, 3)
        inertia = rot @ np.diag(m.body_inertia[b]) @ rot.T  # about the COM, in body axes
        bodies.append(
            {
                "name": m.body(b).name or f"body{b}",
                "parent": int(m.body_parentid[b]),
                "mass": float(m.body_mass[b]),
                "ipos": r(m.body_ipos[b], 17),
                "inertia": r(inertia, 17),
            }
        )
    joints = []
    for j in range(m.njnt):
        dof = m.jnt_dofadr[j]
        joints.append(
            {
                "name": m.joint(j).name,
                "type": int(m.jnt_type[j]),
                "body": int(m.jnt_bodyid[j]),
                "axis": r(m.jnt_axis[j], 17),
                "pos": r(m.jnt_pos[j], 17),
                "limited": bool(m.jnt_limited[j]),
                "range": r(m.jnt_range[j], 17),
                "damping": float(m.dof_damping[dof]),
                "armature": float(m.dof_armature[dof]),
                "stiffness": float(m.jnt_stiffness[j]),
                "qpos0": r(m.qpos0[m.jnt_qposadr[j] : m.jnt_qposadr[j] + (7 if m.jnt_type[j] == 0 else 1)], 17),
            }
        )
    actuators = [
        {"joint": m.joint(m.actuator_trnid[a, 0]).name, "gear": float(m.actuator_gear[a, 0]), "ctrlrange": r(m.actuator_ctrlrange[a], 17)}
        for a in range(m.nu)
    ]
    return {
        "body_invweight0": r(m.body_invweight0, 17),
        "dof_invweight0": r(m.dof_invweight0, 17),
        "nq": m.nq,
        "nv": m.nv,
        "nu": m.nu,
        "timestep": m.opt.timestep,
        "frame_skip": frame_skip,
        "gravity": r(m.opt.gravity, 17),
        "bodies": bodies,
        "joints": joints,
        "actuators": actuators,
    }


def kinematics(m, d):
    return {
        "xpos": r(d.xpos),
        "xquat": r(d.xquat),
        "xipos": r(d.xipos),
        "subtree_com": r(d.subtree_com),
        "cinert": r(d.cinert),
        "cvel": r(d.cvel),
        "site_xpos": r(d.site_xpos),
        "qfrc_actuator": r(d.qfrc_actuator),
    }


def reset(m, d, rng, scale, gaussian):
    mujoco.mj_resetData(m, d)
    qpos = m.qpos0 + rng.uniform(-scale, scale, m.nq)
    qvel = scale * rng.standard_normal(m.nv) if gaussian else rng.uniform(-scale, scale, m.nv)
    d.qpos[:] = qpos
    d.qvel[:] = qvel
    mujoco.mj_forward(m, d)


CONSTRAINT_TYPES = {
    int(mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF): "frictionloss",
    int(mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT): "limit",
    int(mujoco.mjtConstraint.mjCNSTR_CONTACT_FRICTIONLESS): "contact",
    int(mujoco.mjtConstraint.mjCNSTR_CONTACT_PYRAMIDAL): "contact",
}


def constraints(m, d):
    """Contacts and constraint rows after `mj_forward`, and the forces they give."""
    mujoco.mj_rnePostConstraint(m, d)
    contacts = [
        {
            "geom": [int(c.geom[0]), int(c.geom[1])],
            "dist": float(c.dist),
            "pos": r(c.pos, 17),
            "frame": r(c.frame, 17),
            "includemargin": float(c.includemargin),
            "dim": int(c.dim),
        }
        for c in d.contact[: d.ncon]
    ]
    rows = {"frictionloss": 0, "limit": 0, "contact": 0}
    for t in d.efc_type[: d.nefc]:
        rows[CONSTRAINT_TYPES[int(t)]] += 1
    if mujoco.mj_isSparse(m):
        raise RuntimeError("the reference records dense constraint Jacobians; this model's are sparse")
    n = d.nefc
    efc = {
        "kind": [CONSTRAINT_TYPES[int(t)] for t in d.efc_type[:n]],
        "jac": r(np.asarray(d.efc_J).reshape(-1)[: n * m.nv], 17),
        "pos": r(d.efc_pos[:n], 17),
        "r": r(d.efc_R[:n], 17),
        "aref": r(d.efc_aref[:n], 17),
        "force": r(d.efc_force[:n], 17),
    }
    return {
        "contacts": contacts,
        "rows": rows,
        "efc": efc,
        "qacc": r(d.qacc, 17),
        "qfrc_bias": r(d.qfrc_bias, 17),
        "qfrc_constraint": r(d.qfrc_constraint, 17),
        "cfrc_ext": r(d.cfrc_ext, 17),
    }


def one_step_from(m, qpos, qvel, qacc_warmstart, action, frame_skip):
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    d.qvel[:] = qvel
    d.qacc_warmstart[:] = qacc_warmstart
    d.ctrl[:] = action
    mujoco.mj_forward(m, d)
    kin = kinematics(m, d)
    kin.update(constraints(m, d))
    mujoco.mj_step(m, d, nstep=frame_skip)
    return kin, d.qpos.copy(), d.qvel.copy()


GYM_IDS = {
    "hopper": "Hopper-v5",
    "walker2d": "Walker2d-v5",
    "half_cheetah": "HalfCheetah-v5",
    "ant": "Ant-v5",
    "humanoid": "Humanoid-v5",
    "inverted_double_pendulum": "InvertedDoublePendulum-v5",
}
ENV_SEEDS = [0, 1]
ENV_STEPS = 60


def x_position(task, env):
    u = env.unwrapped
    if task == "ant":
        return float(u.data.body("torso").xpos[0])
    if task == "humanoid":
        from gymnasium.envs.mujoco.humanoid_v5 import mass_center

        return float(mass_center(u.model, u.data)[0])
    return float(u.data.qpos[0])


def at_state(env, qpos, qvel, action):
    u = env.unwrapped
    u.data.ctrl[:] = action
    u.set_state(qpos, qvel)
    mujoco.mj_rnePostConstraint(u.model, u.data)


def env_steps(task):
    kwargs = {} if task in ("half_cheetah", "inverted_double_pendulum") else {"terminate_when_unhealthy": False}
    env = gymnasium.make(GYM_IDS[task], **kwargs)
    u = env.unwrapped
    steps = []
    for seed in ENV_SEEDS:
        env.reset(seed=seed)
        act_rng = np.random.default_rng(seed + 1000)
        lo, hi = env.action_space.low, env.action_space.high
        for t in range(ENV_STEPS):
            action = act_rng.uniform(lo, hi).astype(np.float64)
            qpos0, qvel0, warm0 = u.data.qpos.copy(), u.data.qvel.copy(), u.data.qacc_warmstart.copy()
            obs, reward, terminated, _, returned_info = u.step(action)
            qpos1, qvel1 = u.data.qpos.copy(), u.data.qvel.copy()
            # Gymnasium's functions at the recorded states.
            at_state(env, qpos0, qvel0, action)
            x0 = x_position(task, env)
            at_state(env, qpos1, qvel1, action)
            x1 = x_position(task, env)
            ref_obs = u._get_obs()
            if task == "inverted_double_pendulum":
                tip_x, _, tip_z = u.data.site_xpos[0]
                ref_terminated = bool(tip_z <= 1)
                ref_reward, ref_info = u._get_rew(tip_x, tip_z, ref_terminated)
            else:
                ref_reward, ref_info = u._get_rew((x1 - x0) / u.dt, action)
                ref_terminated = not u.is_healthy if task != "half_cheetah" else False
            steps.append(
                {
                    "seed": seed,
                    "t": t,
                    "qpos_before": r(qpos0, 17),
                    "qvel_before": r(qvel0, 17),
                    "qacc_warmstart_before": r(warm0, 17),
                    "action": r(action, 17),
                    "qpos": r(qpos1, 17),
                    "qvel": r(qvel1, 17),
                    "returned_obs": r(obs),
                    "returned_reward": float(reward),
                    "returned_terminated": bool(terminated),
                    "returned_info": {k: float(np.asarray(v).ravel()[0]) if np.size(v) == 1 else r(v, 17) for k, v in returned_info.items()},
                    "obs": r(ref_obs),
                    "reward": float(ref_reward),
                    "unhealthy": bool(ref_terminated),
                    "info": {k: float(v) for k, v in ref_info.items()},
                }
            )
            # Continue from the true state of the rollout.
            u.set_state(qpos1, qvel1)
    env.close()
    return steps


EPISODE_SEEDS = [0, 1, 2, 3, 4]
ROLLOUT_STEPS = 1000
SATURATED_STEPS = 10_000
SATURATED_RUNS = 5
# Runs of a pattern whose first SATURATED_RUNS spread by more than round-off of the depth itself.
SATURATED_CHAOTIC_RUNS = 25
SATURATED_CHAOTIC_SPREAD = 1e-9


def six_digits(a):
    return np.array([float(f"{x:.6g}") for x in a])


def healthy_flag(task):
    """Whether the task can run on past an unhealthy state (Gymnasium's `terminate_when_unhealthy`)."""
    return task not in ("half_cheetah", "inverted_double_pendulum")


def random_rollout(task, seed):
    """Random actions from the seed's reset: the actions, the per-step rewards of the task with
    termination off (where it can be switched off; else until it ends) and the step at which the
    terminating task ends (its episode length)."""
    term = gymnasium.make(GYM_IDS[task])
    free = gymnasium.make(GYM_IDS[task], terminate_when_unhealthy=False) if healthy_flag(task) else None
    term.reset(seed=seed)
    if free is not None:
        free.reset(seed=seed)
    act_rng = np.random.default_rng(seed + 1000)
    lo, hi = term.action_space.low, term.action_space.high
    actions, rewards, ended = [], [], None
    for t in range(ROLLOUT_STEPS):
        a = six_digits(act_rng.uniform(lo, hi))
        actions.append([float(x) for x in a])
        if ended is None:
            _, reward, terminated, truncated, _ = term.step(a)
            if terminated or truncated:
                ended = t + 1
        if free is None:
            rewards.append(float(reward))
            if ended is not None:
                break
        else:
            _, reward, _, truncated, _ = free.step(a)
            rewards.append(float(reward))
            if truncated:
                break
    term.close()
    if free is not None:
        free.close()
    return actions, rewards, ended


def chaos_floor(task, seed, actions, rewards):
    """MuJoCo against itself: the same rollout from the reset state with qpos moved by 1e-15·N(0, 1).
    Returns how many steps the per-step rewards stay within 1e-6 (relative to 1 + |r|) of the
    unperturbed rollout's, and the perturbed rollout's return: how far round-off carries."""
    env = gymnasium.make(GYM_IDS[task], **({"terminate_when_unhealthy": False} if healthy_flag(task) else {}))
    env.reset(seed=seed)
    u = env.unwrapped
    qpos = u.data.qpos + 1e-15 * np.random.default_rng(seed + 2000).standard_normal(u.model.nq)
    u.set_state(qpos, u.data.qvel.copy())
    perturbed = []
    for a in actions:
        _, reward, terminated, truncated, _ = env.step(np.array(a))
        perturbed.append(float(reward))
        if terminated or truncated:
            break
    env.close()
    ref = np.array(rewards[: len(perturbed)])
    apart = np.abs(np.array(perturbed) - ref) > 1e-6 * (1 + np.abs(ref))
    return (int(np.argmax(apart)) if apart.any() else len(perturbed)), float(sum(perturbed))


def episodes(task):
    env = gymnasium.make(GYM_IDS[task])
    out = []
    for seed in EPISODE_SEEDS:
        obs, _ = env.reset(seed=seed)
        u = env.unwrapped
        rec = {"seed": seed, "reset_qpos": r(u.data.qpos, 17), "reset_qvel": r(u.data.qvel, 17), "reset_obs": r(obs, 17)}
        zero = np.zeros(env.action_space.shape)
        length, ret, done = 0, 0.0, False
        while not done:
            _, reward, terminated, truncated, _ = env.step(zero)
            length, ret, done = length + 1, ret + reward, terminated or truncated
        rec["zero_length"], rec["zero_return"] = length, float(ret)
        actions, rewards, ended = random_rollout(task, seed)
        rec["random_actions"], rec["random_rewards"], rec["random_length"] = actions, rewards, ended
        rec["chaos_horizon"], rec["chaos_return"] = chaos_floor(task, seed, actions, rewards)
        out.append(rec)
    env.close()
    return out


def lowest_point(m, d, geoms):
    """The lowest z of the given sphere and capsule geoms at the current qpos."""
    mujoco.mj_kinematics(m, d)
    low = np.inf
    for g in geoms:
        z, radius = d.geom_xpos[g][2], m.geom_size[g][0]
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
            z -= abs(d.geom_xmat[g][8]) * m.geom_size[g][1]
        low = min(low, z - radius)
    return float(low)


def saturated(task, runs=SATURATED_RUNS, patterns=("plus", "minus", "alternating"), chaotic_runs=SATURATED_CHAOTIC_RUNS):
    """The lowest point any floor-colliding geom reaches under 10 000 control steps of each
    saturated action pattern from the seed-0 reset state, and again from that state moved by
    1e-15·N(0, 1) (`runs` − 1 times): the spread round-off alone gives MuJoCo over such a run.
    A pattern whose `runs` lows spread by more than SATURATED_CHAOTIC_SPREAD is run on to
    `chaotic_runs` (run k moved by `default_rng(k)`, so the first `runs` are the same either way)."""
    env = gymnasium.make(GYM_IDS[task], **({"terminate_when_unhealthy": False} if healthy_flag(task) else {}))
    u = env.unwrapped
    m = u.model
    floor = [g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE]
    geoms = [
        g
        for g in range(m.ngeom)
        if g not in floor
        and any((m.geom_contype[g] & m.geom_conaffinity[f]) or (m.geom_contype[f] & m.geom_conaffinity[g]) for f in floor)
    ]
    out = {}
    for name in patterns:
        lows = []
        k = 0
        while k < runs or (k < chaotic_runs and geoms and max(lows) - min(lows) > SATURATED_CHAOTIC_SPREAD):
            env.reset(seed=0)
            if k > 0:
                u.set_state(u.data.qpos + 1e-15 * np.random.default_rng(k).standard_normal(m.nq), u.data.qvel.copy())
            lo, hi = env.action_space.low, env.action_space.high
            low = np.inf
            for t in range(SATURATED_STEPS):
                a = hi if name == "plus" or (name == "alternating" and t % 2 == 0) else lo
                u.do_simulation(a, u.frame_skip)
                if not (np.all(np.isfinite(u.data.qpos)) and np.all(np.isfinite(u.data.qvel))):
                    raise RuntimeError(f"{task}: MuJoCo diverged under {name} actions at step {t}")
                if geoms:
                    low = min(low, lowest_point(m, u.data, geoms))
            lows.append(float(low) if geoms else None)
            k += 1
        out[name] = lows if geoms else None
    env.close()
    return out


def recorded_states(m, frame_skip, scale, gaussian):
    """States of random-action rollouts that ignore termination (every EVERY-th control step of
    STEPS, seeds SEEDS), each with MuJoCo's quantities there and the state one control step on."""
    d = mujoco.MjData(m)
    states = []
    for seed in SEEDS:
        rng = np.random.default_rng(seed)
        act_rng = np.random.default_rng(seed + 1000)
        reset(m, d, rng, scale, gaussian)
        lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
        for t in range(STEPS):
            action = act_rng.uniform(lo, hi)
            if t % EVERY == 0:
                kin, qpos1, qvel1 = one_step_from(m, d.qpos.copy(), d.qvel.copy(), d.qacc_warmstart.copy(), action, frame_skip)
                states.append(
                    {
                        "seed": seed,
                        "t": t,
                        "qpos": r(d.qpos, 17),
                        "qvel": r(d.qvel, 17),
                        "qacc_warmstart": r(d.qacc_warmstart, 17),
                        "action": r(action, 17),
                        **kin,
                        "next_qpos": r(qpos1, 17),
                        "next_qvel": r(qvel1, 17),
                    }
                )
            d.ctrl[:] = action
            mujoco.mj_step(m, d, nstep=frame_skip)
            if not np.all(np.isfinite(d.qpos)):
                raise RuntimeError(f"{m}: MuJoCo diverged at seed {seed}, step {t}")
    return states


CAPSULE_PAIRS = 600


def capsule_pairs():
    """MuJoCo's contacts between two free capsules in random poses (a third with independent axes,
    a third nearly parallel, a third nearly anti-parallel, within 1e-9 to 1e-3 rad), margin 0: the
    reference for the capsule–capsule collider's parallel branch, which the task rollouts rarely
    reach."""
    rng = np.random.default_rng(7)
    xml = """<mujoco><worldbody>
<body><freejoint/><geom type="capsule" size="{} {}" quat="{} {} {} {}"/></body>
<body pos="{} {} {}"><freejoint/><geom type="capsule" size="{} {}" quat="{} {} {} {}"/></body>
</worldbody></mujoco>"""

    def quat_to_z(axis):
        q = np.zeros(4)
        mujoco.mju_quatZ2Vec(q, axis)
        return q

    out = []
    for k in range(CAPSULE_PAIRS):
        a1 = rng.normal(size=3)
        a1 /= np.linalg.norm(a1)
        kind = k % 3
        a2 = rng.normal(size=3) if kind == 0 else a1 * (1 if kind == 1 else -1) + rng.normal(size=3) * 10 ** rng.uniform(-9, -3)
        a2 /= np.linalg.norm(a2)
        r1, r2 = rng.uniform(0.03, 0.1, 2)
        h1, h2 = rng.uniform(0.05, 0.3, 2)
        offset = rng.normal(size=3) * 0.08
        values = (r1, h1, *quat_to_z(a1), *offset, r2, h2, *quat_to_z(a2))
        m = mujoco.MjModel.from_xml_string(xml.format(*(float(x) for x in values)))
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        out.append({
            "capsules": [
                {"pos": r(d.geom_xpos[g], 17), "axis": r(d.geom_xmat[g].reshape(3, 3)[:, 2], 17), "size": r(m.geom_size[g][:2], 17)}
                for g in (0, 1)
            ],
            "contacts": [{"dist": float(c.dist), "pos": r(c.pos, 17), "normal": r(c.frame[:3], 17)} for c in d.contact[: d.ncon]],
        })
    return out


def write(name, out, items="states"):
    path = os.path.join(OUT, f"{name}.json")
    with open(path, "w") as f:
        json.dump(out, f, separators=(",", ":"))
    print(f"wrote {path}: {len(out[items])} {items}, {os.path.getsize(path) / 1e6:.2f} MB")


def rewrite_saturated(generator):
    """Replaces only the `saturated` field of each task's golden file, keeping the rest as it is;
    refuses a file written by other versions, whose fields would then mix two MuJoCos."""
    for task in TASKS:
        path = os.path.join(OUT, f"{task}.json")
        with open(path) as f:
            out = json.load(f)
        if out["generator"] != generator:
            sys.exit(f"{path} was written by {out['generator']!r}, not {generator!r}: regenerate it whole")
        out["saturated"] = saturated(task)
        write(task, out)


def main():
    generator = f"scripts/mujoco_reference.py (mujoco {mujoco.__version__}, gymnasium {gymnasium.__version__})"
    if sys.argv[1:] == ["--saturated-only"]:
        return rewrite_saturated(generator)
    if sys.argv[1:]:
        sys.exit(f"unknown arguments {sys.argv[1:]}, expected none or --saturated-only")
    os.makedirs(OUT, exist_ok=True)
    for task, (xml, frame_skip, scale, gaussian) in TASKS.items():
        m = mujoco.MjModel.from_xml_path(os.path.join(ASSETS, xml))
        write(task, {
            "generator": generator,
            "task": task,
            "model": model_facts(m, frame_skip),
            "states": recorded_states(m, frame_skip, scale, gaussian),
            "env_steps": env_steps(task),
            "episodes": episodes(task),
            "saturated": saturated(task),
        })
    # The test-only model variants of the converter (tests/golden/models/): states only.
    sys.path.insert(0, os.path.join(ROOT, "models"))
    import mjcf2urdf

    for name, (xml, frame_skip, change) in mjcf2urdf.TEST_VARIANTS.items():
        base = next(t for t, v in TASKS.items() if v[0] == xml)
        _, _, scale, gaussian = TASKS[base]
        m = mjcf2urdf.load(xml, change)
        write(name, {"generator": generator, "task": name, "model": model_facts(m, frame_skip), "states": recorded_states(m, frame_skip, scale, gaussian)})
    write("capsule_pairs", {"generator": generator, "pairs": capsule_pairs()}, items="pairs")


if __name__ == "__main__":
    main()
