//! The Rapier backend: a model as one Rapier multibody, with MuJoCo's state layout, actuation,
//! contact filter and derived quantities read off Rapier's bodies.
//!
//! Rapier's solver and contact model are not MuJoCo's: contacts are Rapier's stiff ones and the
//! integrator is first order, in f32. What that costs is measured in `sim/tests/dynamics_parity.rs`
//! and `docs/FIDELITY.md`.

mod constraint_force;
mod contact_forces;
mod joint_chains;
mod kinematics;
mod limits;
mod world;

pub use world::{RapierSettings, RapierWorld};
