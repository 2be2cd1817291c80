//! `sim`: the six Gymnasium MuJoCo locomotion tasks on Rapier multibodies.
//!
//! # Map
//! - [`task_id`]: the registry of the six tasks (names, Gymnasium ids, space sizes).
//! - [`error`]: the crate's error type.
//! - [`model`]: URDF + companion loading; the six converted models are embedded.
//! - [`physics`]: the Rapier multibody [`World`](physics::World) in MuJoCo's conventions.
//! - [`env`]: the [`Env`] interface, [`TimeLimit`] and the registry [`make`].
//! - [`tasks`]: the six Gymnasium v5 tasks, one short file each.
//!
//! # Differences from MuJoCo
//! - Rapier's solver, not MuJoCo's: rigid-ish contacts (critically damped floor contacts) instead of
//!   MuJoCo's soft `solref`/`solimp` ones, and a first-order integrator instead of RK4; the one-step
//!   fidelity is measured in `tests/dynamics_parity.rs`.
//! - f32 state (Rapier's precision) instead of f64.
//! - `cfrc_ext` comes from the last Rapier substep's contact impulses.
//!
//! # Limitations
//! - InvertedDoublePendulum's observation reports the slider limit force as 0.
//! - Humanoid self-contacts use the floor's friction rule (MuJoCo's condim 1 makes them frictionless).
//! - Only Gymnasium v5 semantics (no v4 option yet).

pub mod env;
pub mod error;
pub mod model;
pub mod physics;
pub mod task_id;
pub mod tasks;

pub use error::{Error, Result};
pub use env::{make, Env, Info, Step, TimeLimit};
pub use task_id::TaskId;
