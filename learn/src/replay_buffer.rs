//! The replay buffer: preallocated struct-of-arrays `(s, a, r, s', terminated)` in `f32`,
//! sampled uniformly into a reused [`Batch`].

use crate::error::{Error, Result};
use rand::Rng;

/// Capacity of the paper's protocol: every transition of a 1M-step run is kept.
pub const DEFAULT_CAPACITY: usize = 1_000_000;

/// A ring buffer of transitions; once full, the oldest transition is overwritten.
#[derive(Clone, Debug)]
pub struct ReplayBuffer {
    obs_dim: usize,
    act_dim: usize,
    capacity: usize,
    len: usize,
    next: usize,
    obs: Vec<f32>,
    actions: Vec<f32>,
    rewards: Vec<f32>,
    next_obs: Vec<f32>,
    terminated: Vec<f32>,
}

/// A sampled minibatch, one transition per column (`obs` is `obs_dim × B`, column-major).
#[derive(Clone, Debug, Default)]
pub struct Batch {
    /// Number of transitions.
    pub size: usize,
    /// `s`, `obs_dim × B`.
    pub obs: Vec<f32>,
    /// `a`, `act_dim × B`.
    pub actions: Vec<f32>,
    /// `r`, length B.
    pub rewards: Vec<f32>,
    /// `s'`, `obs_dim × B`.
    pub next_obs: Vec<f32>,
    /// `d`: 1.0 where the episode terminated (not truncated) at this transition.
    pub terminated: Vec<f32>,
    /// Buffer index of each sampled transition.
    pub indices: Vec<usize>,
}

impl ReplayBuffer {
    /// A buffer for `capacity` transitions, its arrays allocated (zeroed) up front.
    pub fn new(obs_dim: usize, act_dim: usize, capacity: usize) -> Result<Self> {
        if capacity == 0 || obs_dim == 0 || act_dim == 0 {
            return Err(Error::Config(format!(
                "replay buffer needs positive sizes, got capacity {capacity}, obs_dim {obs_dim}, act_dim {act_dim}"
            )));
        }
        Ok(Self {
            obs_dim,
            act_dim,
            capacity,
            len: 0,
            next: 0,
            obs: vec![0.0; capacity * obs_dim],
            actions: vec![0.0; capacity * act_dim],
            rewards: vec![0.0; capacity],
            next_obs: vec![0.0; capacity * obs_dim],
            terminated: vec![0.0; capacity],
        })
    }

    /// A buffer of [`DEFAULT_CAPACITY`] transitions.
    pub fn with_default_capacity(obs_dim: usize, act_dim: usize) -> Result<Self> {
        Self::new(obs_dim, act_dim, DEFAULT_CAPACITY)
    }

    /// Number of stored transitions.
    pub fn len(&self) -> usize {
        self.len
    }
    /// Whether nothing is stored yet.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Maximum number of transitions.
    pub fn capacity(&self) -> usize {
        self.capacity
    }
    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }
    /// Action width.
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }
    /// Bytes held by the arrays.
    pub fn memory_bytes(&self) -> usize {
        4 * (self.obs.capacity()
            + self.actions.capacity()
            + self.rewards.capacity()
            + self.next_obs.capacity()
            + self.terminated.capacity())
    }

    /// Stores one transition, overwriting the oldest once full.
    ///
    /// Wrong lengths and non-finite numbers are rejected (nothing is stored).
    pub fn push(&mut self, obs: &[f32], action: &[f32], reward: f32, next_obs: &[f32], terminated: bool) -> Result<()> {
        for (what, v, n) in
            [("observation", obs, self.obs_dim), ("action", action, self.act_dim), ("next observation", next_obs, self.obs_dim)]
        {
            if v.len() != n {
                return Err(Error::Shape { what: format!("replay buffer {what}"), got: v.len(), expected: n });
            }
            if v.iter().any(|x| !x.is_finite()) {
                return Err(Error::NonFinite { what: format!("replay buffer {what}") });
            }
        }
        if !reward.is_finite() {
            return Err(Error::NonFinite { what: "replay buffer reward".into() });
        }
        let i = self.next;
        self.obs[i * self.obs_dim..(i + 1) * self.obs_dim].copy_from_slice(obs);
        self.actions[i * self.act_dim..(i + 1) * self.act_dim].copy_from_slice(action);
        self.rewards[i] = reward;
        self.next_obs[i * self.obs_dim..(i + 1) * self.obs_dim].copy_from_slice(next_obs);
        self.terminated[i] = if terminated { 1.0 } else { 0.0 };
        self.next = (i + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
        Ok(())
    }

    /// Draws `size` transitions uniformly with replacement into `batch`, reusing its buffers.
    ///
    /// # Panics
    /// If the buffer is empty.
    #[track_caller]
    pub fn sample_into(&self, size: usize, rng: &mut impl Rng, batch: &mut Batch) {
        assert!(self.len > 0, "cannot sample from an empty replay buffer");
        batch.size = size;
        batch.indices.clear();
        batch.indices.extend((0..size).map(|_| rng.random_range(0..self.len)));
        let (od, ad) = (self.obs_dim, self.act_dim);
        batch.obs.resize(size * od, 0.0);
        batch.next_obs.resize(size * od, 0.0);
        batch.actions.resize(size * ad, 0.0);
        batch.rewards.resize(size, 0.0);
        batch.terminated.resize(size, 0.0);
        for (k, &i) in batch.indices.iter().enumerate() {
            batch.obs[k * od..(k + 1) * od].copy_from_slice(&self.obs[i * od..(i + 1) * od]);
            batch.next_obs[k * od..(k + 1) * od].copy_from_slice(&self.next_obs[i * od..(i + 1) * od]);
            batch.actions[k * ad..(k + 1) * ad].copy_from_slice(&self.actions[i * ad..(i + 1) * ad]);
            batch.rewards[k] = self.rewards[i];
            batch.terminated[k] = self.terminated[i];
        }
    }

    /// The stored transition at buffer index `i`: `(s, a, r, s', terminated)`.
    ///
    /// # Panics
    /// If `i` is not below [`ReplayBuffer::len`].
    #[track_caller]
    pub fn get(&self, i: usize) -> (&[f32], &[f32], f32, &[f32], bool) {
        assert!(i < self.len, "index {i} is past the {} stored transitions", self.len);
        let (od, ad) = (self.obs_dim, self.act_dim);
        (
            &self.obs[i * od..(i + 1) * od],
            &self.actions[i * ad..(i + 1) * ad],
            self.rewards[i],
            &self.next_obs[i * od..(i + 1) * od],
            self.terminated[i] != 0.0,
        )
    }

    /// The stored transitions as tensors of `len` rows (`buffer.obs` `[len, obs_dim]`, …), for checkpoints.
    pub fn tensors(&self) -> Vec<crate::tensor_io::TensorRef<'_>> {
        let (n, od, ad) = (self.len, self.obs_dim, self.act_dim);
        vec![
            ("buffer.obs".into(), vec![n, od], &self.obs[..n * od]),
            ("buffer.actions".into(), vec![n, ad], &self.actions[..n * ad]),
            ("buffer.rewards".into(), vec![n], &self.rewards[..n]),
            ("buffer.next_obs".into(), vec![n, od], &self.next_obs[..n * od]),
            ("buffer.terminated".into(), vec![n], &self.terminated[..n]),
        ]
    }

    /// Load destinations for a checkpoint of `len` transitions whose next write goes to `next`;
    /// sets the counters (the caller loads the tensors right after).
    pub fn prepare_restore(&mut self, len: usize, next: usize) -> Result<Vec<crate::tensor_io::TensorMut<'_>>> {
        if len > self.capacity || next >= self.capacity || (len < self.capacity && next != len) {
            return Err(Error::Config(format!(
                "replay checkpoint of {len} transitions (next {next}) does not fit capacity {}",
                self.capacity
            )));
        }
        self.len = len;
        self.next = next;
        let (n, od, ad) = (len, self.obs_dim, self.act_dim);
        Ok(vec![
            ("buffer.obs".into(), vec![n, od], &mut self.obs[..n * od]),
            ("buffer.actions".into(), vec![n, ad], &mut self.actions[..n * ad]),
            ("buffer.rewards".into(), vec![n], &mut self.rewards[..n]),
            ("buffer.next_obs".into(), vec![n, od], &mut self.next_obs[..n * od]),
            ("buffer.terminated".into(), vec![n], &mut self.terminated[..n]),
        ])
    }

    /// Buffer index that the next [`ReplayBuffer::push`] writes.
    pub fn write_position(&self) -> usize {
        self.next
    }
}
