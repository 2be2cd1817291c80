//! The shared machinery of the algorithms: trained networks with targets, the critics and their
//! `min_j`, the decomposed Q network, the deterministic actor, exploration and QPC's β.

mod actor;
mod beta;
mod critics;
mod decomposed_q;
mod exploration;
mod network;

pub use actor::DeterministicActor;
pub use beta::BetaSchedule;
pub use critics::Critics;
pub use decomposed_q::{argmax_rows, DecomposedQ};
pub use exploration::{add_gaussian_noise, standard_normal, BinExploration};
pub use network::TrainedNet;
