//! The deterministic continuous actor `μ_p(s) = tanh(·)` with its target, trained TD3-style on
//! `J_p = −mean Q_1(s, μ_p(s))` (TD3, DDPG, QPC, D3PC-CA, TD3-DQ).

use super::critics::Critics;
use super::network::TrainedNet;
use crate::adam::AdamConfig;
use crate::error::Result;
use crate::losses::deterministic_actor_loss;
use crate::nn::Activation;
use faer::Par;
use rand::Rng;

/// `μ_p` and its target `μ_p'`.
#[derive(Clone, Debug)]
pub struct DeterministicActor {
    /// The network `[obs, hidden..., M]` with tanh output, and its target.
    pub net: TrainedNet,
    actions: Vec<f32>,
    q: Vec<f32>,
    dq: Vec<f32>,
    grad: Vec<f32>,
}

impl DeterministicActor {
    /// A tanh actor for `act_dim` dimensions.
    pub fn new(obs_dim: usize, act_dim: usize, hidden: &[usize], adam: AdamConfig, rng: &mut impl Rng) -> Self {
        let mut sizes = vec![obs_dim];
        sizes.extend_from_slice(hidden);
        sizes.push(act_dim);
        Self {
            net: TrainedNet::new(&sizes, Activation::Tanh, true, adam, rng),
            actions: Vec::new(),
            q: Vec::new(),
            dq: Vec::new(),
            grad: Vec::new(),
        }
    }

    /// One step on `J_p = −mean_b Q_1(s_b, μ_p(s_b))` (TD3 paper, eq. 6's deterministic policy gradient).
    /// The critic's parameters are untouched. Returns `J_p`.
    pub fn train(&mut self, obs: &[f32], critics: &mut Critics, par: Par) -> Result<f64> {
        self.actions.clear();
        self.actions.extend_from_slice(self.net.forward(obs, par));
        let batch = obs.len() / self.net.net.input_dim();
        self.q.resize(batch, 0.0);
        self.dq.resize(self.actions.len(), 0.0);
        critics.value_and_action_grad(0, obs, &self.actions, &mut self.q, &mut self.dq, par);
        self.grad.resize(self.actions.len(), 0.0);
        let loss = deterministic_actor_loss(&self.q, &self.dq, &mut self.grad);
        self.net.step(&self.grad, None, par, "actor")?;
        Ok(loss)
    }
}
