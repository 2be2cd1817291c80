//! `sim`: the six Gymnasium MuJoCo locomotion tasks on Rapier multibodies.
//!
//! # Map
//! - [`task_id`]: the registry of the six tasks (names, Gymnasium ids, space sizes).
//! - [`error`]: the crate's error type.
//! - [`model`]: URDF + companion loading; the six converted models are embedded.
//! - [`physics`]: the Rapier multibody [`World`](physics::World) in MuJoCo's conventions.
//!
//! # Limitations
//! The physics (URDF models on Rapier multibodies) and the task functions are not built yet:
//! this crate holds the task registry that the learning stack and the program already use.

pub mod error;
pub mod model;
pub mod physics;
pub mod task_id;

pub use error::{Error, Result};
pub use task_id::TaskId;
