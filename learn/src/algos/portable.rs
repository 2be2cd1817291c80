//! The portable evaluation policy an agent exports: its acting networks and the rule that turns
//! their outputs into the action of `act(…, explore = false)`, in files that need nothing of this
//! library to read (`scripts/eval_in_mujoco.py` reads them with numpy alone).

use crate::components::DeterministicActor;
use crate::error::Result;
use crate::nn::{Activation, Mlp};
use crate::tensor_io::serialize_tensors;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// How the networks' outputs become the action in `[-1, 1]^M` (bin `n` of `N` is the centre
/// `−1 + (2n + 1)/N`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PolicyKind {
    /// Per dimension, the bin with the largest of its `N` outputs of the one network (`policy` or
    /// `qd`, `M·N` outputs): SD2PC's most likely bin, D3PC's and TD3-DQ's greedy `μ(s)`.
    ArgmaxBins,
    /// QPC's `clip(β · argmax_bins(qd) + (1 − β) · actor, −1, 1)`.
    QpcMixture,
    /// The `actor` network's output as it is (its output layer is tanh).
    TanhActor,
    /// `tanh` of the first `M` outputs (the means) of SAC's `actor`.
    SacMean,
}

/// An agent's evaluation policy: what [`super::Agent::portable_policy`] gives.
pub struct PortablePolicy<'a> {
    /// The rule.
    pub kind: PolicyKind,
    /// The acting networks, by the names the rule gives them.
    pub networks: Vec<(&'static str, &'a Mlp)>,
    /// Bins per dimension, for the kinds that read bins.
    pub n_bins: Option<usize>,
    /// QPC's mixing weight β at export.
    pub beta: Option<f64>,
}

/// One network's architecture, as `policy.json` gives it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NetworkSpec {
    /// Layer widths, input first.
    pub sizes: Vec<usize>,
    /// The activation after every hidden layer.
    pub hidden_activation: Activation,
    /// The activation after the output layer.
    pub output_activation: Activation,
}

/// The policy's part of `policy.json`: the rule, the networks' architectures and the rule's scalars.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PolicySpec {
    /// The rule.
    pub kind: PolicyKind,
    /// Each network's architecture, by name; its weights are `{name}.{layer}.weight|bias` in the
    /// safetensors file.
    pub networks: BTreeMap<&'static str, NetworkSpec>,
    /// Bins per dimension (none for the continuous kinds).
    pub n_bins: Option<usize>,
    /// QPC's β (none for the other kinds).
    pub beta: Option<f64>,
}

impl<'a> PortablePolicy<'a> {
    /// [`PolicyKind::ArgmaxBins`] on the network `net`, named `name`, of `n_bins` bins.
    pub(crate) fn argmax_bins(name: &'static str, net: &'a Mlp, n_bins: usize) -> Self {
        Self { kind: PolicyKind::ArgmaxBins, networks: vec![(name, net)], n_bins: Some(n_bins), beta: None }
    }

    /// [`PolicyKind::TanhActor`] on `actor`.
    pub(crate) fn tanh_actor(actor: &'a DeterministicActor) -> Self {
        Self { kind: PolicyKind::TanhActor, networks: vec![("actor", &actor.net.net)], n_bins: None, beta: None }
    }

    /// The bytes of `policy.safetensors`: every network's layers under PyTorch-style names
    /// (`{name}.{l}.weight` of shape `[out, in]`, `{name}.{l}.bias`); `path` names it in errors.
    pub fn weights(&self, path: &Path) -> Result<Vec<u8>> {
        let tensors: Vec<_> = self.networks.iter().flat_map(|(name, net)| net.tensors(name)).collect();
        serialize_tensors(path, &tensors, None)
    }

    /// The description that goes into `policy.json`.
    pub fn spec(&self) -> PolicySpec {
        let networks = self
            .networks
            .iter()
            .map(|(name, net)| {
                (
                    *name,
                    NetworkSpec {
                        sizes: net.sizes().to_vec(),
                        hidden_activation: net.hidden_activation(),
                        output_activation: net.output_activation(),
                    },
                )
            })
            .collect();
        PolicySpec { kind: self.kind, networks, n_bins: self.n_bins, beta: self.beta }
    }
}
