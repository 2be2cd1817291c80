"""d2pc's vector environment steps as Gymnasium's ``SyncVectorEnv`` over the single d2pc
environments does, bit for bit: observations, rewards, terminations, truncations and the batched
infos and their masks, across autoresets, time limits, seeds and partial resets; with one
thread and with several."""

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import d2pc
from conftest import actions


def sync_reference(gym_id, num_envs, **kwargs):
    """Gymnasium's own vectorisation of the single environments."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        return gymnasium.make_vec(f"d2pc/{gym_id}", num_envs=num_envs, vectorization_mode="sync", **kwargs)


def assert_same(ours, theirs, what):
    """Equal to the bit, keys, dtypes and shapes included (infos: dicts of arrays)."""
    if isinstance(theirs, dict):
        assert set(ours) == set(theirs), f"{what}: keys {sorted(ours)} against {sorted(theirs)}"
        for key in theirs:
            assert_same(ours[key], theirs[key], f"{what}[{key!r}]")
        return
    ours, theirs = np.asarray(ours), np.asarray(theirs)
    assert ours.dtype == theirs.dtype and ours.shape == theirs.shape, f"{what}: {ours.dtype}{ours.shape} against {theirs.dtype}{theirs.shape}"
    assert ours.tobytes() == theirs.tobytes(), f"{what}: {ours} against {theirs}"


def run_both(gym_id, num_envs, threads, steps, seed=0, **kwargs):
    """Steps d2pc's and Gymnasium's vector environments with the same actions; returns how many
    sub-episodes ended."""
    ours = d2pc.make_vec(gym_id, num_envs=num_envs, threads=threads, **kwargs)
    theirs = sync_reference(gym_id, num_envs, **kwargs)
    assert ours.single_observation_space == theirs.single_observation_space
    assert ours.action_space == theirs.action_space and ours.observation_space == theirs.observation_space
    assert ours.metadata["autoreset_mode"] == theirs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    for a, b, what in zip(ours.reset(seed=seed), theirs.reset(seed=seed), ("obs", "infos")):
        assert_same(a, b, f"reset {what}")
    ended = 0
    for t, action in enumerate(actions(ours.action_space, steps, seed=seed + 100)):
        results = ours.step(action), theirs.step(action)
        for a, b, what in zip(*results, ("obs", "rewards", "terminations", "truncations", "infos")):
            assert_same(a, b, f"step {t} {what}")
        ended += int(np.sum(results[0][2] | results[0][3]))
    return ended


# 4 threads for 5 environments: blocks of 2, 2, 1 and none.
@pytest.mark.parametrize("threads", [1, 3, 4])
def test_hopper_steps_as_sync_vector_env_through_terminations_and_time_limits(threads):
    ended = run_both("Hopper-v5", num_envs=5, threads=threads, steps=150, max_episode_steps=40)
    assert ended >= 10  # autoresets after both terminations and truncations were compared


@pytest.mark.parametrize("gym_id", ["Humanoid-v5", "Ant-v5", "InvertedDoublePendulum-v4", "HalfCheetah-v5"])
def test_every_kind_of_info_batches_as_sync_vector_env(gym_id):
    assert run_both(gym_id, num_envs=3, threads=2, steps=40, seed=7, max_episode_steps=15) >= 3


def test_the_rapier_backend_and_task_options_vectorise_the_same():
    run_both("Walker2d-v5", num_envs=2, threads=2, steps=30, physics="rapier", healthy_reward=0.5, max_episode_steps=12)


def test_seed_lists_and_partial_resets_are_sync_vector_envs():
    ours, theirs = d2pc.make_vec("Hopper-v5", num_envs=3), sync_reference("Hopper-v5", 3)
    for a, b, what in zip(ours.reset(seed=[4, 11, 2**70]), theirs.reset(seed=[4, 11, 2**70]), ("obs", "infos")):
        assert_same(a, b, f"reset from a list of seeds: {what}")
    step = actions(ours.action_space, 1, seed=0)[0]
    ours.step(step), theirs.step(step)
    mask = np.array([False, True, False])
    for a, b, what in zip(ours.reset(seed=5, options={"reset_mask": mask}), theirs.reset(seed=5, options={"reset_mask": mask}),
                          ("obs", "infos")):
        assert_same(a, b, f"partial reset {what}")
    for a, b, what in zip(ours.step(step), theirs.step(step), ("obs", "rewards", "terminations", "truncations", "infos")):
        assert_same(a, b, f"step after the partial reset: {what}")


def test_gymnasium_make_vec_builds_d2pcs_vector_env_with_its_spec():
    envs = gymnasium.make_vec("d2pc/Ant-v5", num_envs=2, threads=2, max_episode_steps=7)
    assert isinstance(envs.unwrapped, d2pc.VectorMujocoTaskEnv) and envs.spec.id == "d2pc/Ant-v5"
    envs.reset(seed=0)
    zero = np.zeros(envs.action_space.shape, np.float32)
    truncations = [envs.step(zero)[3] for _ in range(7)]
    assert not np.any(truncations[:-1]) and np.all(truncations[-1])
    assert envs.qpos.shape == (2, 15) and envs.qvel.shape == (2, 14)


def test_disabled_autoreset_refuses_an_ended_environment_until_it_is_reset():
    envs = d2pc.make_vec("Hopper-v5", num_envs=2, max_episode_steps=3, autoreset_mode=AutoresetMode.DISABLED)
    envs.reset(seed=0)
    zero = np.zeros((2, 3))
    for _ in range(3):
        *_, truncations, _ = envs.step(zero)
    assert truncations.all()
    with pytest.raises(RuntimeError, match="autoreset is disabled"):
        envs.step(zero)
    envs.reset(options={"reset_mask": np.array([True, True])})
    assert not envs.step(zero)[3].any()


def test_seedless_first_resets_are_fresh_and_later_ones_continue():
    first, second = d2pc.make_vec("Hopper-v5", num_envs=2), d2pc.make_vec("Hopper-v5", num_envs=2)
    assert not np.array_equal(first.reset()[0], second.reset()[0])
    seeded, reference = d2pc.make_vec("Hopper-v5", num_envs=2), sync_reference("Hopper-v5", 2)
    seeded.reset(seed=1), reference.reset(seed=1)
    assert_same(seeded.reset()[0], reference.reset()[0], "the seedless reset after reset(seed=1)")
