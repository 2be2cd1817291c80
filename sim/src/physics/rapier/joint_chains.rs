//! Root chains: single-dof URDF joints from the world through massless links (the converter's
//! encoding of a MuJoCo root body with several joints), which the world builds as a free root.
//!
//! The planar roots (`rootx`, `rootz`, `rooty`) are such a chain, and Rapier 0.36 mishandles it
//! joint by joint: below a slide followed by a hinge, a link gets almost no floor friction (a
//! pushed Hopper kept sliding at 0.99 m/s; HalfCheetah's feet braked at 0.07 m/s² instead of
//! ~4), and even one planar generic joint from a fixed root leaves its hinged children with a
//! fraction of their friction. A multibody with a free (dynamic) root has none of this, as the
//! Ant shows. So a chain from the world makes its child the multibody's free root: the chain's
//! coordinates are read off that root (`JointKind::RootAxis`), the others are held at zero after
//! every substep, and the massless links are left out. Only where that is exact: axes along ± the
//! world's coordinate axes, all distinct, linear ones first and at most one angular (so the
//! angle is one rotation about one axis), no offset between the joints, and no limits, springs,
//! damping, armature, friction loss or actuators on them. Chains inside a tree (Humanoid's
//! two- and three-hinge bodies) stay joint by joint.
//! Test: `tests/dynamics_parity.rs::planar_bodies_feel_floor_friction`.

use crate::model::Companion;
use std::collections::HashMap;

/// One root chain: its URDF joints from the world down.
pub(crate) struct JointChain<'a> {
    pub joints: Vec<&'a urdf_rs::Joint>,
    /// Per joint: the free root's coordinate it becomes (0–2 linear, 3–5 angular) and the sign of
    /// its URDF axis along that coordinate.
    pub coords: Vec<(usize, f32)>,
}

impl JointChain<'_> {
    /// The link that becomes the free root.
    pub fn child(&self) -> &str {
        &self.joints.last().expect("a chain has joints").child.link
    }

    /// The links between the chain's joints, which the world leaves out.
    pub(crate) fn inner_links(&self) -> impl Iterator<Item = &str> {
        self.joints[..self.joints.len() - 1].iter().map(|j| j.child.link.as_str())
    }
}

/// The root chains of `urdf` that become free roots.
pub(crate) fn root_chains<'a>(urdf: &'a urdf_rs::Robot, companion: &Companion) -> Vec<JointChain<'a>> {
    let links: HashMap<&str, &urdf_rs::Link> = urdf.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    for j in &urdf.joints {
        children.entry(j.parent.link.as_str()).or_default().push(j);
    }
    // A link that only passes motion on: a joint's child with no mass, no collider and one
    // child joint (the world, a root, is none).
    let has_parent = |name: &str| urdf.joints.iter().any(|j| j.child.link == name);
    let is_inner = |name: &str| {
        has_parent(name)
            && links.get(name).is_some_and(|l| l.inertial.mass.value == 0.0 && l.collision.is_empty())
            && children.get(name).is_some_and(|c| c.len() == 1)
    };
    let actuated: Vec<&str> = companion.actuator.iter().map(|a| a.joint.as_str()).collect();
    let plain = |j: &urdf_rs::Joint| {
        let info = companion.joint.iter().find(|i| i.name == j.name);
        !actuated.contains(&j.name.as_str())
            && info.is_some_and(|i| !i.limited && i.stiffness == 0.0 && i.damping == 0.0 && i.armature == 0.0 && i.frictionloss == 0.0)
    };
    let mut chains = Vec::new();
    for head in urdf.joints.iter().filter(|j| j.parent.link == "world") {
        let mut joints = vec![head];
        while is_inner(&joints.last().expect("non-empty").child.link) {
            joints.push(children[joints.last().expect("non-empty").child.link.as_str()][0]);
        }
        // The axes are the world's only if no joint turns the frame; only the first may move it.
        let unturned = joints.iter().all(|j| j.origin.rpy.iter().all(|v| *v == 0.0));
        let unmoved = joints[1..].iter().all(|j| j.origin.xyz.iter().all(|v| *v == 0.0));
        if joints.len() < 2 || !joints.iter().all(|j| plain(j)) || !unturned || !unmoved {
            continue;
        }
        if let Some(coords) = chain_coords(&joints) {
            chains.push(JointChain { joints, coords });
        }
    }
    chains
}

/// Each joint's root coordinate and sign, if the chain is one free root exactly.
fn chain_coords(joints: &[&urdf_rs::Joint]) -> Option<Vec<(usize, f32)>> {
    let mut coords: Vec<(usize, f32)> = Vec::new();
    for j in joints {
        let base = match j.joint_type {
            urdf_rs::JointType::Prismatic => 0,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => 3,
            _ => return None,
        };
        let a = j.axis.xyz;
        let along = (0..3).find(|&k| a[k].abs() == 1.0 && a.iter().enumerate().all(|(i, v)| i == k || *v == 0.0))?;
        coords.push((base + along, a[along].signum() as f32));
    }
    let increasing = coords.windows(2).all(|w| w[0].0 < w[1].0);
    let angular = coords.iter().filter(|(c, _)| *c >= 3).count();
    (increasing && angular <= 1).then_some(coords)
}
