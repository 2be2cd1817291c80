//! Physics: one [`World`] interface over two backends, with MuJoCo's state layout and derived
//! quantities (body frames, centres of mass, `cinert`, `cvel`, `cfrc_ext`, sites).
//!
//! - [`native`]: MuJoCo's own formulation in f64, the default ([`Physics::Native`]).
//! - [`rapier`]: Rapier multibodies in f32 ([`Physics::Rapier`]).

pub mod native;
pub mod rapier;
mod world;

pub use native::NativeWorld;
pub use rapier::{RapierSettings, RapierWorld};
pub use world::{Physics, World};
