//! `qfrc_constraint` on a root slide joint (the IDP cart's rail): the generalized force that the
//! joint's limit exerts, recovered from the momentum balance of the last physics substep.
//!
//! Rapier keeps no multibody limit impulses after a step. For a slide joint between the world and
//! the whole tree, the generalized momentum along the axis is the tree's linear momentum `P`
//! (plus the dof's armature), and nothing internal moves it: `dP/dt = τ_actuator + τ_damping +
//! F_gravity + τ_limit`, so the limit's force is what remains of the measured change. The
//! balance is not exact in discrete time (the poles' swing moves `P` by a few newtons' worth per
//! substep), so, like MuJoCo, the force is reported only while the limit is engaged: the joint
//! within its `margin` of an end of its range.

use super::world::{JointKind, RapierWorld};

impl RapierWorld {
    /// The generalized momentum along joint 0 when it is a slide from the world: `(axis · P) +
    /// armature · q̇`. `None` for every other root (a planar root among them: it is one joint of
    /// three dofs, see `joint_chains.rs`).
    pub(crate) fn root_slide_momentum(&self) -> Option<f64> {
        let single = |j: &&super::world::JointMap| self.multibody().link(j.link).is_some_and(|l| l.joint.ndofs() == 1);
        let j = self.joints.first().filter(|j| j.kind == JointKind::Slide && !self.bodies_set()[j.parent].is_dynamic()).filter(single)?;
        let axis = *self.bodies_set()[j.child].rotation() * j.axis;
        let linear: f64 = self.bodies.iter().map(|b| b.mass * axis.dot(self.bodies_set()[b.handle].linvel()) as f64).sum();
        let (armature, _) = self.slide_passive();
        Some(linear + armature * self.slide_velocity())
    }

    /// The root slide's constraint force from the momentum `before` the last substep of `dt`,
    /// the actuator force `actuation` (before the limit holds it back: MuJoCo counts that part as
    /// constraint force, see `limits.rs`), and the state after it.
    pub(crate) fn root_slide_limit_force(&self, before: f64, dt: f64, actuation: f64) -> f64 {
        let Some(after) = self.root_slide_momentum() else { return 0.0 };
        let info = &self.model().companion.joint[0];
        let j = &self.joints[0];
        let x = self.multibody().link(j.link).expect("link exists").joint.coords()[0] as f64 + j.qpos0;
        let engaged = info.limited && (x <= info.range[0] + info.margin || x >= info.range[1] - info.margin);
        if !engaged {
            return 0.0;
        }
        let axis = *self.bodies_set()[j.child].rotation() * j.axis;
        let g = self.model().companion.model.gravity;
        let gravity =
            (axis.x as f64 * g[0] + axis.y as f64 * g[1] + axis.z as f64 * g[2]) * self.bodies.iter().map(|b| b.mass).sum::<f64>();
        // Rapier's dof damping is implicit: it acts with the end-of-step velocity.
        let (_, damping) = self.slide_passive();
        let damping = -damping * self.slide_velocity();
        (after - before) / dt - actuation - damping - gravity
    }

    /// Joint 0's armature and damping.
    fn slide_passive(&self) -> (f64, f64) {
        let j = &self.model().companion.joint[0];
        (j.armature, j.damping)
    }

    /// Joint 0's velocity.
    fn slide_velocity(&self) -> f64 {
        self.multibody().generalized_velocity()[self.joints[0].rapier_dof] as f64
    }

    /// MuJoCo's `qfrc_constraint[0]` for a model whose root is a slide joint (the limit's force
    /// during the last physics substep); 0 before the first step after a reset or `set_state`,
    /// and for every other model.
    pub(crate) fn root_slide_constraint_force(&self) -> f64 {
        self.slide_limit_force
    }
}
