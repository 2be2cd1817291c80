//! `sim`: the six Gymnasium MuJoCo locomotion tasks on Rapier multibodies.
//!
//! # Map
//! - [`task_id`]: the registry of the six tasks (names, Gymnasium ids, space sizes).
//! - [`error`]: the crate's error type.
//! - [`model`]: URDF + companion loading; the six converted models are embedded.
//! - [`physics`]: the Rapier multibody [`World`](physics::World) in MuJoCo's conventions.
//! - [`env`]: the [`Env`] interface, [`TimeLimit`] and the registry [`make`].
//! - [`tasks`]: the six Gymnasium v5 tasks, one short file each, and their v4 variants.
//!
//! # Differences from MuJoCo
//! - Rapier's solver, not MuJoCo's: rigid-ish contacts (critically damped floor contacts) instead of
//!   MuJoCo's soft `solref`/`solimp` ones, and a first-order integrator instead of RK4; the one-step
//!   fidelity is measured in `tests/dynamics_parity.rs`.
//! - f32 state (Rapier's precision) instead of f64.
//! - Joint limits soft through Rapier's limit softness, mapped from each joint's `solref_limit`
//!   with a calibrated factor (`PhysicsSettings::limit_frequency_scale`), engaged only past the limit;
//!   MuJoCo's impedance (`solimp_limit`) is kept by holding back the actuator force that pushes into
//!   an engaged limit by `1 − d` (`physics/limits.rs`), not by MuJoCo's constraint solve.
//! - `cfrc_ext` comes from the last Rapier substep's contact impulses.
//! - The planar roots (`rootx`, `rootz`, `rooty`) are one free Rapier root held to the plane, not
//!   three joints: built joint by joint, Rapier gave their trees almost no floor friction
//!   (`physics/joint_chains.rs`).
//!
//! # Limitations
//! - InvertedDoublePendulum's slider limit force is recovered from the last substep's momentum
//!   balance while the cart is at its stop (Rapier keeps no multibody limit impulses).
//! - Humanoid self-contacts use the floor's friction rule (MuJoCo's condim 1 makes them frictionless).

pub mod env;
pub mod error;
pub mod model;
pub mod physics;
pub mod task_id;
pub mod tasks;

pub use error::{Error, Result};
pub use env::{make, make_on, Env, Info, Step, TimeLimit};
pub use physics::Physics;
pub use task_id::{GymVersion, TaskId, TaskSpec};
