//! Physics: the [`World`] (one Rapier multibody per model, MuJoCo's state layout) and the
//! derived quantities the tasks read (body frames, centres of mass, `cinert`, `cvel`, sites).

mod constraint_force;
mod contact_forces;
mod joint_chains;
mod kinematics;
mod limits;
mod world;

pub use world::{PhysicsSettings, World};
