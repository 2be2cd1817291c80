//! [`VectorTask`]: `N` environments of one task, stepped together in Rust threads with the GIL
//! released, as Gymnasium 1.x's vector environments step theirs (`d2pc.vector` wraps it in a
//! `gymnasium.vector.VectorEnv`).
//!
//! Each environment is a [`TaskCore`] with its own NumPy generator (Gymnasium's per-env
//! `np_random`), a step count for the time limit (Gymnasium's `TimeLimit`: truncated once
//! `max_episode_steps` steps are taken) and the autoreset rule of `SyncVectorEnv`: with
//! `NextStep`, an environment whose episode ended is reset by the next `step`, which ignores its
//! action and reports the reset observation, reward 0, neither ended, and the reset info; with
//! `Disabled`, stepping it before a reset is an error. Observations are written straight into
//! one `(N, obs_dim)` array.

use crate::core::TaskCore;
use crate::error::to_py;
use crate::info::batch_dict;
use crate::step_pool::StepPool;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use sim::numpy_random::{NumpyGenerator, Pcg64, SeedSequence};
use sim::physics::Physics;
use sim::{Info, TaskSpec};
use std::sync::{Mutex, MutexGuard};

/// What an environment does when its episode has ended (Gymnasium's `AutoresetMode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Autoreset {
    /// Reset on the next step.
    NextStep,
    /// Never: the caller resets it (`reset` with a mask).
    Disabled,
}

/// One environment of the batch.
struct Slot {
    core: TaskCore,
    /// Gymnasium's `np_random` of this environment; `None` until its first reset.
    rng: Option<NumpyGenerator>,
    /// Steps since the episode started.
    elapsed: usize,
    /// Whether the last step ended the episode (terminated or truncated).
    ended: bool,
    /// The info of the last step or reset.
    info: Info,
}

/// What one environment's step returns besides its observation.
#[derive(Clone, Copy, Default)]
struct Outcome {
    reward: f64,
    terminated: bool,
    truncated: bool,
}

impl Slot {
    /// One step of the batch: the step of `action`, or the autoreset, writing the observation
    /// into `obs`.
    fn advance(&mut self, action: &[f64], obs: &mut [f64], max_episode_steps: Option<usize>) -> sim::Result<Outcome> {
        if self.ended {
            let rng = self.rng.as_mut().expect("an ended episode was started by a reset");
            let (reset_obs, info) = self.core.reset(rng)?;
            obs.copy_from_slice(&reset_obs);
            (self.elapsed, self.ended, self.info) = (0, false, info);
            return Ok(Outcome::default());
        }
        let step = self.core.step(action)?;
        obs.copy_from_slice(&step.obs);
        self.elapsed += 1;
        let truncated = step.truncated || max_episode_steps.is_some_and(|limit| self.elapsed >= limit);
        self.ended = step.terminated || truncated;
        self.info = step.info;
        Ok(Outcome { reward: step.reward, terminated: step.terminated, truncated })
    }
}

/// `N` environments of one task.
#[pyclass(module = "d2pc._native")]
pub(crate) struct VectorTask {
    // A pyclass is shared between Python threads; the lock makes the batch `Sync`.
    batch: Mutex<Batch>,
}

/// The batch behind the lock.
struct Batch {
    slots: Vec<Slot>,
    /// The threads besides the caller's; `None`: step on the calling thread alone.
    pool: Option<StepPool<Block>>,
    max_episode_steps: Option<usize>,
    autoreset: Autoreset,
    obs_dim: usize,
    action_dim: usize,
    /// The last observation of every environment (what a partial reset reports for the others).
    last_obs: Vec<f64>,
    /// Why the batch cannot step until it is reset (an environment failed mid-step).
    broken: Option<String>,
}

impl VectorTask {
    fn batch(&self) -> MutexGuard<'_, Batch> {
        self.batch.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }
}

/// The generator a seed gives: `default_rng(seed)`, with `seed` an integer's 32-bit words,
/// lowest first (a Python `int` as NumPy's `SeedSequence` splits it).
fn generator(words: &[u32]) -> NumpyGenerator {
    NumpyGenerator::new(Pcg64::new(&SeedSequence::from_words(words)))
}

/// A contiguous block of environments, stepped by one thread: their slots, actions and limit
/// in, their observations, outcomes and errors out.
#[derive(Default)]
struct Block {
    slots: Vec<Slot>,
    actions: Vec<f64>,
    action_dim: usize,
    obs_dim: usize,
    max_episode_steps: Option<usize>,
    obs: Vec<f64>,
    outcomes: Vec<Outcome>,
    errors: Vec<Option<String>>,
}

impl Block {
    /// Steps the block's environments into its own buffers.
    fn step(&mut self) {
        let (a, d, limit) = (self.action_dim, self.obs_dim, self.max_episode_steps);
        step_slots(&mut self.slots, &self.actions, a, &mut self.obs, d, limit, &mut self.outcomes, &mut self.errors);
    }
}

/// Steps `slots` with their rows of `actions` (`a` wide), writing their rows of `obs` (`d` wide),
/// their outcomes and their errors.
#[allow(clippy::too_many_arguments)] // the block's inputs and its three outputs
fn step_slots(
    slots: &mut [Slot],
    actions: &[f64],
    a: usize,
    obs: &mut [f64],
    d: usize,
    limit: Option<usize>,
    outcomes: &mut [Outcome],
    errors: &mut [Option<String>],
) {
    let work = slots.iter_mut().zip(actions.chunks(a)).zip(obs.chunks_mut(d)).zip(outcomes).zip(errors);
    for ((((slot, action), obs), outcome), error) in work {
        match slot.advance(action, obs, limit) {
            Ok(o) => *outcome = o,
            Err(e) => *error = Some(e.to_string()),
        }
    }
}

impl Batch {
    /// Steps every environment, in contiguous blocks, one per thread (the caller's the first),
    /// writing observations into `obs`.
    fn step_all(&mut self, actions: &[f64], obs: &mut [f64]) -> (Vec<Outcome>, Option<String>) {
        let n = self.slots.len();
        let (a, d, limit) = (self.action_dim, self.obs_dim, self.max_episode_steps);
        let mut outcomes = vec![Outcome::default(); n];
        let mut errors: Vec<Option<String>> = vec![None; n];
        match &mut self.pool {
            None => step_slots(&mut self.slots, actions, a, obs, d, limit, &mut outcomes, &mut errors),
            Some(pool) => {
                // At most as many threads as environments, so the caller's block is full.
                let block = n.div_ceil(pool.threads());
                let mut mine = std::mem::take(&mut self.slots);
                let mut theirs = mine.split_off(block);
                let mut returned = Vec::with_capacity(theirs.len());
                let (own_obs, mut rest_obs) = obs.split_at_mut(block * d);
                let (own_outcomes, mut rest_outcomes) = outcomes.split_at_mut(block);
                let (own_errors, mut rest_errors) = errors.split_at_mut(block);
                let mut next_action = block * a;
                let load = |work: &mut Block| {
                    let count = block.min(theirs.len());
                    work.slots.extend(theirs.drain(..count));
                    work.actions.clear();
                    work.actions.extend_from_slice(&actions[next_action..next_action + count * a]);
                    next_action += count * a;
                    (work.action_dim, work.obs_dim, work.max_episode_steps) = (a, d, limit);
                    work.obs.resize(count * d, 0.0);
                    work.outcomes.clear();
                    work.outcomes.resize(count, Outcome::default());
                    work.errors.clear();
                    work.errors.resize(count, None);
                };
                let own = || step_slots(&mut mine, &actions[..block * a], a, own_obs, d, limit, own_outcomes, own_errors);
                let unload = |work: &mut Block| {
                    let count = work.slots.len();
                    let (obs, o) = std::mem::take(&mut rest_obs).split_at_mut(count * d);
                    obs.copy_from_slice(&work.obs);
                    let (outcomes, u) = std::mem::take(&mut rest_outcomes).split_at_mut(count);
                    outcomes.copy_from_slice(&work.outcomes);
                    let (errors, e) = std::mem::take(&mut rest_errors).split_at_mut(count);
                    for (to, from) in errors.iter_mut().zip(&mut work.errors) {
                        *to = from.take();
                    }
                    (rest_obs, rest_outcomes, rest_errors) = (o, u, e);
                    returned.append(&mut work.slots);
                };
                pool.run(load, own, unload);
                mine.append(&mut returned);
                self.slots = mine;
            }
        }
        let error = errors.into_iter().enumerate().find_map(|(i, e)| e.map(|e| format!("environment {i}: {e}")));
        (outcomes, error)
    }
}

#[pymethods]
impl VectorTask {
    /// `VectorTask(gym_id, num_envs, threads, max_episode_steps, autoreset, physics, options)`:
    /// `num_envs` environments of the task, stepped by `threads` threads, truncated after
    /// `max_episode_steps` steps (`None`: never), with autoreset `"NextStep"` or `"Disabled"`.
    #[new]
    #[pyo3(signature = (gym_id, num_envs, threads = 1, max_episode_steps = Some(1000), autoreset = "NextStep", physics = "native", options = None))]
    fn new(
        gym_id: &str,
        num_envs: usize,
        threads: usize,
        max_episode_steps: Option<usize>,
        autoreset: &str,
        physics: &str,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let spec = TaskSpec::parse(gym_id).map_err(to_py)?;
        let physics: Physics = physics.parse().map_err(to_py)?;
        if num_envs == 0 || threads == 0 || max_episode_steps == Some(0) {
            return Err(PyValueError::new_err(format!(
                "num_envs = {num_envs}, threads = {threads}, max_episode_steps = {max_episode_steps:?}: expected each at least 1"
            )));
        }
        let autoreset = match autoreset {
            "NextStep" => Autoreset::NextStep,
            "Disabled" => Autoreset::Disabled,
            other => return Err(PyValueError::new_err(format!("autoreset mode `{other}`: expected `NextStep` or `Disabled`"))),
        };
        let slots = (0..num_envs)
            .map(|_| Ok(Slot { core: TaskCore::new(spec, physics, options)?, rng: None, elapsed: 0, ended: false, info: Info::new() }))
            .collect::<PyResult<Vec<_>>>()?;
        // More threads than environments would only poll for nothing.
        let threads = threads.min(num_envs);
        let pool = (threads > 1)
            .then(|| StepPool::new(threads - 1, Block::step))
            .transpose()
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start {threads} threads: {e}")))?;
        let env = slots[0].core.env();
        let (obs_dim, action_dim) = (env.observation_dim(), env.action_dim());
        let last_obs = vec![0.0; num_envs * obs_dim];
        let batch = Batch { slots, pool, max_episode_steps, autoreset, obs_dim, action_dim, last_obs, broken: None };
        Ok(Self { batch: Mutex::new(batch) })
    }

    /// `reset(seeds, mask)`: resets the environments `i` with `mask[i]` (all without a mask),
    /// environment `i` from `default_rng(seeds[i])` (the seed's 32-bit words, lowest first), or
    /// continuing its generator where `seeds[i]` is `None`. Returns `(obs, infos)`, the others'
    /// observations as they were.
    #[pyo3(signature = (seeds, mask = None))]
    fn reset<'py>(&self, py: Python<'py>, seeds: Vec<Option<Vec<u32>>>, mask: Option<Vec<bool>>) -> PyResult<Bound<'py, PyTuple>> {
        let mut batch = self.batch();
        let batch = &mut *batch;
        let n = batch.slots.len();
        let mask = mask.unwrap_or_else(|| vec![true; n]);
        if seeds.len() != n || mask.len() != n {
            return Err(PyValueError::new_err(format!("{} seeds and {} mask entries, expected {n} of each", seeds.len(), mask.len())));
        }
        for (i, (slot, seed)) in batch.slots.iter().zip(&seeds).enumerate() {
            if mask[i] && seed.is_none() && slot.rng.is_none() {
                return Err(PyValueError::new_err(format!("environment {i} was never seeded: its first reset needs a seed")));
            }
        }
        let d = batch.obs_dim;
        let result: sim::Result<()> = py.detach(|| {
            for (i, (slot, seed)) in batch.slots.iter_mut().zip(seeds).enumerate().filter(|(i, _)| mask[*i]) {
                if let Some(words) = seed {
                    slot.rng = Some(generator(&words));
                }
                let (obs, info) = slot.core.reset(slot.rng.as_mut().expect("checked above"))?;
                batch.last_obs[i * d..(i + 1) * d].copy_from_slice(&obs);
                (slot.elapsed, slot.ended, slot.info) = (0, false, info);
            }
            Ok(())
        });
        if let Err(e) = result {
            batch.broken = Some(e.to_string());
            return Err(to_py(e));
        }
        if mask.iter().all(|&m| m) {
            batch.broken = None;
        }
        let obs = PyArray1::from_slice(py, &batch.last_obs).reshape([n, d])?;
        let obs: Bound<'py, PyArray2<f64>> = obs;
        let infos = batch_dict(py, n, batch.slots.iter().zip(&mask).map(|(slot, &m)| m.then_some(&slot.info)))?;
        (obs, infos).into_pyobject(py)
    }

    /// `step(actions)` with `actions` a C-contiguous float64 array `(num_envs, action_dim)`:
    /// `(obs, rewards, terminations, truncations, infos)`. Every action is checked before any
    /// environment steps (a wrong shape or a non-finite entry is a `ValueError`).
    fn step<'py>(&self, py: Python<'py>, actions: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyTuple>> {
        let mut batch = self.batch();
        let batch = &mut *batch;
        let (n, a, d) = (batch.slots.len(), batch.action_dim, batch.obs_dim);
        if let Some(why) = &batch.broken {
            return Err(PyRuntimeError::new_err(format!("the vector environment must be reset: {why}")));
        }
        if actions.shape() != [n, a] {
            return Err(PyValueError::new_err(format!("actions have shape {:?}, expected ({n}, {a})", actions.shape())));
        }
        let actions = actions.as_slice().map_err(|_| PyValueError::new_err("actions must be a C-contiguous array"))?;
        for (i, (slot, action)) in batch.slots.iter().zip(actions.chunks(a)).enumerate() {
            if slot.rng.is_none() {
                return Err(PyRuntimeError::new_err(format!(
                    "environment {i} was never reset: reset the vector environment before stepping"
                )));
            }
            if slot.ended && batch.autoreset == Autoreset::Disabled {
                return Err(PyRuntimeError::new_err(format!("environment {i}'s episode ended: reset it (autoreset is disabled)")));
            }
            let name = slot.core.spec().gym_id();
            sim::env::check_action(&name, action, a).map_err(|e| PyValueError::new_err(format!("environment {i}: {e}")))?;
        }
        let obs = PyArray2::<f64>::zeros(py, [n, d], false);
        // SAFETY: the array is new and C-contiguous, and no Python code sees it before it is returned.
        let obs_rows = unsafe { obs.as_slice_mut() }.expect("a new array is contiguous");
        let (outcomes, error) = py.detach(|| batch.step_all(actions, obs_rows));
        if let Some(why) = error {
            batch.broken = Some(why.clone());
            return Err(PyValueError::new_err(why));
        }
        batch.last_obs.copy_from_slice(obs_rows);
        let rewards = PyArray1::from_iter(py, outcomes.iter().map(|o| o.reward));
        let terminations = PyArray1::from_iter(py, outcomes.iter().map(|o| o.terminated));
        let truncations = PyArray1::from_iter(py, outcomes.iter().map(|o| o.truncated));
        let infos = batch_dict(py, n, batch.slots.iter().map(|slot| Some(&slot.info)))?;
        (obs, rewards, terminations, truncations, infos).into_pyobject(py)
    }

    /// Observation size.
    #[getter]
    fn observation_dim(&self) -> usize {
        self.batch().obs_dim
    }

    /// The actuators' control ranges, `(low, high)`.
    #[getter]
    fn action_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let batch = self.batch();
        let env = batch.slots[0].core.env();
        (env.action_low(), env.action_high())
    }

    /// Seconds per step.
    #[getter]
    fn dt(&self) -> f64 {
        self.batch().slots[0].core.env().dt()
    }

    /// Each environment's `(qpos, qvel)`, as `(N, nq)` and `(N, nv)` arrays.
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let batch = self.batch();
        let n = batch.slots.len();
        let world = batch.slots[0].core.world();
        let (nq, nv) = (world.nq(), world.nv());
        let qpos: Vec<f64> = batch.slots.iter().flat_map(|s| s.core.world().qpos().to_vec()).collect();
        let qvel: Vec<f64> = batch.slots.iter().flat_map(|s| s.core.world().qvel().to_vec()).collect();
        let qpos: Bound<'py, PyArray2<f64>> = PyArray1::from_vec(py, qpos).reshape([n, nq])?;
        let qvel: Bound<'py, PyArray2<f64>> = PyArray1::from_vec(py, qvel).reshape([n, nv])?;
        (qpos, qvel).into_pyobject(py)
    }
}
