//! The continuous critics `Q_j(s, a)` on `[s; a]` with their targets: twin for every algorithm
//! except DDPG (one). `min_j` over them is taken here, once.

use super::network::TrainedNet;
use crate::adam::AdamConfig;
use crate::error::{Error, Result};
use crate::losses::critic_loss;
use crate::nn::{critic_on_coordinate_variants, Activation, VariantScratch};
use faer::{MatRef, Par};
use rand::Rng;

/// `count` critics, each a [`TrainedNet`] with a target copy.
#[derive(Clone, Debug)]
pub struct Critics {
    /// `Q_1, Q_2, …` with their targets `Q'_j`.
    pub nets: Vec<TrainedNet>,
    obs_dim: usize,
    act_dim: usize,
    input: Vec<f32>,
    scratch: Vec<CriticScratch>,
    grad_input: Vec<f32>,
}

/// What one critic's computation writes, so that the critics can run on separate threads.
#[derive(Clone, Debug, Default)]
struct CriticScratch {
    variants: VariantScratch,
    values: Vec<f32>,
    grad_q: Vec<f32>,
}

impl Critics {
    /// `count` critics `[obs_dim + act_dim, hidden..., 1]` with ReLU hidden layers.
    pub fn new(count: usize, obs_dim: usize, act_dim: usize, hidden: &[usize], adam: AdamConfig, rng: &mut impl Rng) -> Self {
        let mut sizes = vec![obs_dim + act_dim];
        sizes.extend_from_slice(hidden);
        sizes.push(1);
        Self {
            nets: (0..count).map(|_| TrainedNet::new(&sizes, Activation::Identity, true, adam, rng)).collect(),
            obs_dim,
            act_dim,
            input: Vec::new(),
            scratch: vec![CriticScratch::default(); count],
            grad_input: Vec::new(),
        }
    }

    /// Runs `work(critic, its scratch, input, par)` for every critic. With several threads the
    /// critics run side by side, the threads divided among them: they are independent, and one
    /// small product split across threads gains far less than two products on a thread each.
    fn for_each_critic<R: Send>(
        &mut self,
        par: Par,
        work: impl Fn(&mut TrainedNet, &mut CriticScratch, &[f32], Par) -> R + Sync,
    ) -> Vec<R> {
        let threads = match par {
            Par::Seq => 1,
            Par::Rayon(n) => n.get(),
        };
        let count = self.nets.len();
        let input = &self.input[..];
        let pairs = self.nets.iter_mut().zip(self.scratch.iter_mut());
        if threads < 2 || count < 2 {
            return pairs.map(|(net, scratch)| work(net, scratch, input, par)).collect();
        }
        let each = threads / count;
        let inner = if each >= 2 { Par::rayon(each) } else { Par::Seq };
        let work = &work;
        let mut results: Vec<Option<R>> = (0..count).map(|_| None).collect();
        // On the threads of rayon's pool (which faer's products use too), so that no thread is
        // started per call.
        rayon::scope(|scope| {
            for ((net, scratch), result) in pairs.zip(results.iter_mut()) {
                scope.spawn(move |_| *result = Some(work(net, scratch, input, inner)));
            }
        });
        results.into_iter().map(|r| r.expect("every critic ran")).collect()
    }

    /// Number of critics.
    pub fn len(&self) -> usize {
        self.nets.len()
    }

    /// Whether there are no critics (never, once built).
    pub fn is_empty(&self) -> bool {
        self.nets.is_empty()
    }

    fn fill_input(&mut self, obs: &[f32], actions: &[f32]) {
        let (od, ad) = (self.obs_dim, self.act_dim);
        let batch = obs.len() / od;
        assert_eq!(actions.len(), ad * batch, "critic actions are not act_dim × B");
        self.input.resize((od + ad) * batch, 0.0);
        for (b, col) in self.input.chunks_exact_mut(od + ad).enumerate() {
            col[..od].copy_from_slice(&obs[b * od..(b + 1) * od]);
            col[od..].copy_from_slice(&actions[b * ad..(b + 1) * ad]);
        }
    }

    /// `out = min_j Q'_j(s, a)` over the target critics (no gradient).
    pub fn target_min(&mut self, obs: &[f32], actions: &[f32], out: &mut [f32], par: Par) {
        self.fill_input(obs, actions);
        self.for_each_critic(par, |net, scratch, input, par| {
            scratch.values.clear();
            scratch.values.extend_from_slice(net.infer_target(input, par));
        });
        self.min_of_values(out);
    }

    /// `out = min_j` of each critic's `values`, in critic order.
    fn min_of_values(&self, out: &mut [f32]) {
        out.copy_from_slice(&self.scratch[0].values);
        for scratch in &self.scratch[1..] {
            for (o, &v) in out.iter_mut().zip(&scratch.values) {
                if v < *o {
                    *o = v;
                }
            }
        }
    }

    /// One Adam step of every critic on `J = mean_b (Q_j(s, a) − y)²`; returns the losses.
    pub fn train(&mut self, obs: &[f32], actions: &[f32], targets: &[f32], par: Par) -> Result<Vec<f64>> {
        self.fill_input(obs, actions);
        let results = self.for_each_critic(par, |net, scratch, input, par| {
            scratch.grad_q.resize(targets.len(), 0.0);
            let loss = critic_loss(net.forward(input, par), targets, &mut scratch.grad_q);
            if !loss.is_finite() {
                return Err(None);
            }
            net.step(&scratch.grad_q, None, par, "critic").map_err(Some)?;
            Ok(loss)
        });
        results
            .into_iter()
            .enumerate()
            .map(|(j, r)| r.map_err(|e| e.unwrap_or_else(|| Error::NonFinite { what: format!("critic {} loss", j + 1) })))
            .collect()
    }

    /// `out[b·M·N + m·N + n] = min_j Q_j(s_b, {bins[n], ã_b}_m)` over the online critics. These are
    /// constants of the decomposed losses: nothing here is differentiated.
    pub fn min_on_variants(&mut self, obs: &[f32], base_actions: &[f32], bins: &[f32], out: &mut [f32], par: Par) {
        let batch = obs.len() / self.obs_dim;
        let (od, ad) = (self.obs_dim, self.act_dim);
        let s = MatRef::from_column_major_slice(obs, od, batch);
        let a = MatRef::from_column_major_slice(base_actions, ad, batch);
        self.for_each_critic(par, |net, scratch, _, par| {
            scratch.values.resize(out.len(), 0.0);
            critic_on_coordinate_variants(&net.net, s, a, bins, &mut scratch.values, &mut scratch.variants, par);
        });
        self.min_of_values(out);
    }

    /// `Q_j(s, a)` and `∂Q_j/∂a` of online critic `j`; the critic's parameters are not touched.
    pub fn value_and_action_grad(&mut self, j: usize, obs: &[f32], actions: &[f32], q_out: &mut [f32], dq_da: &mut [f32], par: Par) {
        self.fill_input(obs, actions);
        let batch = q_out.len();
        q_out.copy_from_slice(self.nets[j].forward(&self.input, par));
        let ones = vec![1.0f32; batch];
        let in_dim = self.obs_dim + self.act_dim;
        self.grad_input.resize(in_dim * batch, 0.0);
        self.nets[j].input_gradient(&ones, &mut self.grad_input, par);
        for (b, col) in self.grad_input.chunks_exact(in_dim).enumerate() {
            dq_da[b * self.act_dim..(b + 1) * self.act_dim].copy_from_slice(&col[self.obs_dim..]);
        }
    }

    /// `min_j Q_j(s, a)` and the action gradient of the critic attaining the minimum, per sample (SAC).
    pub fn min_and_action_grad(&mut self, obs: &[f32], actions: &[f32], q_out: &mut [f32], dq_da: &mut [f32], par: Par) {
        self.value_and_action_grad(0, obs, actions, q_out, dq_da, par);
        let ad = self.act_dim;
        let (mut q, mut g) = (vec![0.0f32; q_out.len()], vec![0.0f32; dq_da.len()]);
        for j in 1..self.len() {
            self.value_and_action_grad(j, obs, actions, &mut q, &mut g, par);
            for b in 0..q_out.len() {
                if q[b] < q_out[b] {
                    q_out[b] = q[b];
                    dq_da[b * ad..(b + 1) * ad].copy_from_slice(&g[b * ad..(b + 1) * ad]);
                }
            }
        }
    }

    /// `θ'_j ← τ θ_j + (1 − τ) θ'_j` for every critic.
    pub fn soft_update(&mut self, tau: f64) {
        for n in &mut self.nets {
            n.soft_update(tau);
        }
    }
}
