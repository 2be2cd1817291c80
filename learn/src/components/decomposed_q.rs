//! D3PC's decomposed Q network `Q_d(s) ∈ R^{M×N}`, its greedy policy `μ(s)` and its loss (eq. 33).

use super::critics::Critics;
use super::network::TrainedNet;
use crate::adam::AdamConfig;
use crate::bins::BinGrid;
use crate::error::{Error, Result};
use crate::losses::decomposed_q_loss;
use crate::nn::Activation;
use faer::Par;
use rand::Rng;

/// `Q_d` with its target `Q_d'` (no softmax: the values live on the whole real line, appendix B.4).
#[derive(Clone, Debug)]
pub struct DecomposedQ {
    /// The network `[obs, hidden..., M·N]` and its target.
    pub net: TrainedNet,
    act_dim: usize,
    n_bins: usize,
    base: Vec<f32>,
    q_min: Vec<f32>,
    grad: Vec<f32>,
    qd: Vec<f32>,
}

impl DecomposedQ {
    /// A decomposed Q network for `act_dim` dimensions of `n_bins` bins.
    pub fn new(obs_dim: usize, act_dim: usize, n_bins: usize, hidden: &[usize], adam: AdamConfig, rng: &mut impl Rng) -> Self {
        let mut sizes = vec![obs_dim];
        sizes.extend_from_slice(hidden);
        sizes.push(act_dim * n_bins);
        Self {
            net: TrainedNet::new(&sizes, Activation::Identity, true, adam, rng),
            act_dim,
            n_bins,
            base: Vec::new(),
            q_min: Vec::new(),
            grad: Vec::new(),
            qd: Vec::new(),
        }
    }

    /// The greedy bins `μ(s)` (argmax per row, first maximum on ties) of the online or target network.
    pub fn greedy(&mut self, obs: &[f32], target: bool, par: Par, bins_out: &mut Vec<usize>) {
        let q = if target { self.net.infer_target(obs, par) } else { self.net.infer(obs, par) };
        argmax_rows(q, self.n_bins, bins_out);
    }

    /// The greedy joint action `μ(s)` as bin centres, `M × B`.
    pub fn greedy_actions(&mut self, obs: &[f32], target: bool, grid: &BinGrid, par: Par, out: &mut Vec<f32>) {
        let mut bins = Vec::new();
        self.greedy(obs, target, par, &mut bins);
        out.clear();
        out.extend(bins.iter().map(|&k| grid.value(k)));
    }

    /// One step on eq. 33: `J_d = (1/B) Σ_b Σ_m Σ_n (Q_d(s)_{m,n} − min_j Q_j(s, {c_n, μ(s)}_m))²`, with
    /// `μ(s)` the online greedy action and the online critics as constants. Returns `J_d`.
    pub fn train(&mut self, obs: &[f32], critics: &mut Critics, grid: &BinGrid, par: Par) -> Result<f64> {
        let batch = obs.len() / self.net.net.input_dim();
        self.qd.clear();
        self.qd.extend_from_slice(self.net.forward(obs, par));
        let mut bins = Vec::new();
        argmax_rows(&self.qd, self.n_bins, &mut bins);
        self.base.clear();
        self.base.extend(bins.iter().map(|&k| grid.value(k)));
        self.q_min.resize(batch * self.act_dim * self.n_bins, 0.0);
        critics.min_on_variants(obs, &self.base, grid.centres(), &mut self.q_min, par);
        self.grad.resize(self.qd.len(), 0.0);
        let loss = decomposed_q_loss(&self.qd, &self.q_min, batch, &mut self.grad); // eq. 33
        if !loss.is_finite() {
            return Err(Error::NonFinite { what: "decomposed Q loss".into() });
        }
        self.net.step(&self.grad, None, par, "decomposed Q")?;
        Ok(loss)
    }
}

/// Index of the largest entry of each row of `n` values (the first on ties).
pub fn argmax_rows(values: &[f32], n: usize, out: &mut Vec<usize>) {
    out.clear();
    out.extend(values.chunks_exact(n).map(|row| {
        let mut best = 0;
        for k in 1..n {
            if row[k] > row[best] {
                best = k;
            }
        }
        best
    }));
}
