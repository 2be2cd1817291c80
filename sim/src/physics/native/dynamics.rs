//! The smooth dynamics: body velocities (MuJoCo's `mj_comVel`), passive joint forces
//! (`mj_passive`), the bias force `c(q, v)` by recursive Newton–Euler (`mj_rne` with zero
//! acceleration, gravity included), actuation, and the external contact wrench of each body
//! after the solve (`mj_rnePostConstraint`'s `cfrc_ext`).

use super::data::NativeData;
use super::math::*;
use super::model::NativeModel;
use crate::model::JointType;

/// `cvel` (each body's `[ω; v at c]`) and `cdof_dot` (how each dof's motion turns with the bodies
/// above it). A free joint's translations are world-fixed (`cdof_dot = 0`); its three rotations
/// all use the velocity after the translation, as MuJoCo's convention for body-frame rates.
pub(crate) fn com_vel(m: &NativeModel, d: &mut NativeData) {
    d.cvel[0] = [0.0; 6];
    for b in 1..m.nbody {
        let mut v = d.cvel[m.body_parent[b]];
        for j in m.body_jnt_start[b]..m.body_jnt_start[b] + m.body_jnt_count[b] {
            let dof = m.jnt_dofadr[j];
            match m.jnt_type[j] {
                JointType::Free => {
                    for k in 0..3 {
                        d.cdof_dot[dof + k] = [0.0; 6];
                        add_scaled6(&mut v, &d.cdof[dof + k], d.qvel[dof + k]);
                    }
                    for k in 3..6 {
                        d.cdof_dot[dof + k] = cross_motion(&v, &d.cdof[dof + k]);
                    }
                    for k in 3..6 {
                        add_scaled6(&mut v, &d.cdof[dof + k], d.qvel[dof + k]);
                    }
                }
                _ => {
                    d.cdof_dot[dof] = cross_motion(&v, &d.cdof[dof]);
                    add_scaled6(&mut v, &d.cdof[dof], d.qvel[dof]);
                }
            }
        }
        d.cvel[b] = v;
    }
}

/// Joint springs `−k (q − q_spring)` (slides and hinges) and dampers `−b v`.
pub(crate) fn passive(m: &NativeModel, d: &mut NativeData) {
    for i in 0..m.nv {
        d.qfrc_passive[i] = -m.dof_damping[i] * d.qvel[i];
    }
    for j in 0..m.jnt_type.len() {
        if m.jnt_stiffness[j] != 0.0 && matches!(m.jnt_type[j], JointType::Slide | JointType::Hinge) {
            let a = m.jnt_qposadr[j];
            d.qfrc_passive[m.jnt_dofadr[j]] -= m.jnt_stiffness[j] * (d.qpos[a] - m.qpos_spring[a]);
        }
    }
}

/// `qfrc_bias = c(q, v)`: the generalised force that holds the bodies at zero joint acceleration
/// against gravity and the velocity-product terms. Forward: the bias acceleration of each body
/// (gravity enters as the world accelerating upwards); backward: each body's force, summed up the
/// tree and projected on the dofs.
pub(crate) fn bias(m: &NativeModel, d: &mut NativeData) {
    let g = m.gravity;
    d.cacc[0] = [0.0, 0.0, 0.0, -g[0], -g[1], -g[2]];
    for b in 1..m.nbody {
        let mut a = d.cacc[m.body_parent[b]];
        for i in m.body_dof_start[b]..m.body_dof_start[b] + m.body_dof_count[b] {
            add_scaled6(&mut a, &d.cdof_dot[i], d.qvel[i]);
        }
        d.cacc[b] = a;
        // f = I a + v ×* (I v)
        let momentum = inertia_mul(&d.cinert[b], &d.cvel[b]);
        let f = inertia_mul(&d.cinert[b], &a);
        let gyro = cross_force(&d.cvel[b], &momentum);
        d.cfrc[b] = std::array::from_fn(|k| f[k] + gyro[k]);
    }
    for b in (1..m.nbody).rev() {
        let p = m.body_parent[b];
        if p != 0 {
            let child = d.cfrc[b];
            add_scaled6(&mut d.cfrc[p], &child, 1.0);
        }
    }
    for i in 0..m.nv {
        d.qfrc_bias[i] = dot6(&d.cdof[i], &d.cfrc[m.dof_body[i]]);
    }
}

/// `qfrc_actuator`: each motor's `gear · ctrl`, the control clamped to its range when limited.
pub(crate) fn actuation(m: &NativeModel, d: &mut NativeData) {
    d.qfrc_actuator.fill(0.0);
    for a in 0..m.nu {
        let [lo, hi] = m.actuator_ctrlrange[a];
        let u = if m.actuator_ctrllimited[a] { d.ctrl[a].clamp(lo, hi) } else { d.ctrl[a] };
        d.qfrc_actuator[m.actuator_dof[a]] += m.actuator_gear[a] * u;
    }
}

/// `cfrc_ext`: each active contact's force (from its rows' forces) applied at the contact point,
/// minus on geom 0's body and plus on geom 1's, as `[torque about c; force]` in world axes. The
/// world body keeps zero.
pub(crate) fn contact_wrenches(m: &NativeModel, d: &mut NativeData) {
    for w in d.cfrc_ext.iter_mut() {
        *w = [0.0; 6];
    }
    for k in 0..d.contacts.len() {
        let con = d.contacts[k];
        let Some(row) = con.efc_address else { continue };
        let pair = &m.pairs[con.pair];
        // Force in the contact frame: a pyramid's edges (n ± μ t) give the normal as their sum
        // and each tangent as μ times the difference of its pair.
        let local = if pair.condim == 1 {
            [d.rows.force[row], 0.0, 0.0]
        } else {
            let f = &d.rows.force[row..row + 4];
            [f[0] + f[1] + f[2] + f[3], pair.friction[0] * (f[0] - f[1]), pair.friction[1] * (f[2] - f[3])]
        };
        let force = mat_t_vec(&con.frame, local);
        for (side, sign) in [(0usize, -1.0f64), (1, 1.0)] {
            let b = m.geom_body[con.geom[side]];
            if b == 0 {
                continue;
            }
            let torque = cross(sub(con.pos, d.subtree_com[m.body_root[b]]), force);
            let wrench = [torque[0], torque[1], torque[2], force[0], force[1], force[2]];
            add_scaled6(&mut d.cfrc_ext[b], &wrench, sign);
        }
    }
}
