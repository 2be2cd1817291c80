//! Forward kinematics (MuJoCo's `mj_kinematics`, `mj_comPos`): body, geom and site frames from
//! `qpos`, then the centre-of-mass quantities every dynamics pass works in.
//!
//! Spatial quantities (`cinert`, `cdof`, `cvel`) live in MuJoCo's "c-frame": world axes, with the
//! reference point at the centre of mass of the body's whole tree (`subtree_com[body_root]`), so
//! that bodies of one tree can be added without transport.

use super::data::NativeData;
use super::math::*;
use super::model::NativeModel;
use crate::model::JointType;

/// A frame in the world: origin, orientation (a unit quaternion) and its rotation matrix.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Frame {
    pub pos: V3,
    pub quat: Quat,
    pub mat: M3,
}

impl Frame {
    /// The world's own frame.
    pub(crate) const WORLD: Frame = Frame { pos: [0.0; 3], quat: [1.0, 0.0, 0.0, 0.0], mat: IDENTITY };
}

/// Body frames from `qpos` (see [`body_frame`]), then the inertial, geom and site frames.
pub(crate) fn kinematics(m: &NativeModel, d: &mut NativeData) {
    for b in 1..m.nbody {
        let p = m.body_parent[b];
        let (pos, quat) = body_frame(m, &d.qpos, b, (d.xpos[p], d.xquat[p], &d.xmat[p]), |j, anchor, axis| {
            d.xanchor[j] = anchor;
            d.xaxis[j] = axis;
        });
        d.xpos[b] = pos;
        d.xquat[b] = quat;
        d.xmat[b] = quat_to_mat(quat);
        d.xipos[b] = add(pos, mat_vec(&d.xmat[b], m.body_ipos[b]));
        d.ximat[b] = frame_rotation(quat, &d.xmat[b], m.body_iquat[b]);
    }
    for g in 0..m.geom_type.len() {
        let b = m.geom_body[g];
        d.geom_xpos[g] = geom_centre(m, g, d.xpos[b], &d.xmat[b]);
        d.geom_xmat[g] = geom_rotation(m, g, d.xquat[b], &d.xmat[b]);
    }
    for s in 0..m.site_body.len() {
        let b = m.site_body[s];
        d.site_xpos[s] = add(d.xpos[b], mat_vec(&d.xmat[b], m.site_pos[s]));
    }
}

/// Body `b`'s origin and orientation (a unit quaternion), from its parent's origin, orientation
/// and rotation matrix and from its joints at `qpos`: a hinge turns about its anchor by
/// `q − qpos0`, a slide moves along its axis by `q − qpos0`, a free joint sets the frame directly
/// (its quaternion normalised for the frame only: `qpos` keeps it as given). `joint` receives
/// each of the body's joints with its anchor and axis in the world.
#[inline]
pub(crate) fn body_frame(
    m: &NativeModel,
    qpos: &[f64],
    b: usize,
    (parent_pos, parent_quat, parent_mat): (V3, Quat, &M3),
    mut joint: impl FnMut(usize, V3, V3),
) -> (V3, Quat) {
    let mut pos = add(parent_pos, mat_vec(parent_mat, m.body_pos[b]));
    let mut quat = quat_mul(parent_quat, m.body_quat[b]);
    for j in m.body_jnt_start[b]..m.body_jnt_start[b] + m.body_jnt_count[b] {
        let a = m.jnt_qposadr[j];
        if m.jnt_type[j] == JointType::Free {
            pos = [qpos[a], qpos[a + 1], qpos[a + 2]];
            quat = quat_normalize([qpos[a + 3], qpos[a + 4], qpos[a + 5], qpos[a + 6]]);
            joint(j, pos, [0.0, 0.0, 1.0]);
            continue;
        }
        let axis = quat_rotate(quat, m.jnt_axis[j]);
        let anchor = add(quat_rotate(quat, m.jnt_pos[j]), pos);
        joint(j, anchor, axis);
        let q = qpos[a] - m.qpos0[a];
        match m.jnt_type[j] {
            JointType::Slide => pos = add_scaled(pos, axis, q),
            JointType::Hinge => {
                quat = quat_mul(quat, quat_axis_angle(m.jnt_axis[j], q));
                // Keep the anchor in place: the body turns about it, not about its origin.
                pos = sub(anchor, quat_rotate(quat, m.jnt_pos[j]));
            }
            JointType::Free | JointType::Ball => unreachable!("rejected by NativeModel::new"),
        }
    }
    (pos, quat_normalize(quat))
}

/// Geom `g`'s centre, from its body's origin and rotation. (Always inlined, as is
/// [`geom_rotation`]: a call per geom of every forward pass costs more than the arithmetic.)
#[inline(always)]
pub(crate) fn geom_centre(m: &NativeModel, g: usize, body_pos: V3, body_mat: &M3) -> V3 {
    add(body_pos, mat_vec(body_mat, m.geom_pos[g]))
}

/// Geom `g`'s rotation, from its body's orientation and rotation matrix.
#[inline(always)]
pub(crate) fn geom_rotation(m: &NativeModel, g: usize, body_quat: Quat, body_mat: &M3) -> M3 {
    frame_rotation(body_quat, body_mat, m.geom_quat[g])
}

/// The rotation of a frame at `offset` from a body (as MuJoCo's `mj_local2Global`, read in its
/// source to settle the rounding): the matrix of the unnormalised product `body ⊗ offset`, or the
/// body's own matrix when the offset is exactly the identity (MuJoCo's compiler decides that
/// within a tolerance). The two agree exactly there (a product with the identity quaternion is
/// exact), so the copy only saves the arithmetic.
#[inline(always)]
fn frame_rotation(body_quat: Quat, body_mat: &M3, offset: Quat) -> M3 {
    if offset == [1.0, 0.0, 0.0, 0.0] {
        *body_mat
    } else {
        quat_to_mat(quat_mul(body_quat, offset))
    }
}

/// `subtree_com`, `cinert` (each body's inertia about its tree's reference point, world axes)
/// and `cdof` (each dof's motion, `[axis; axis × (c − anchor)]` for a turn).
pub(crate) fn com_pos(m: &NativeModel, d: &mut NativeData) {
    // Mass-weighted centres of mass, accumulated leaves first (parents come before children).
    for b in 0..m.nbody {
        d.subtree_com[b] = scale(d.xipos[b], m.body_mass[b]);
    }
    for b in (1..m.nbody).rev() {
        let p = m.body_parent[b];
        d.subtree_com[p] = add(d.subtree_com[p], d.subtree_com[b]);
    }
    for b in 0..m.nbody {
        let total = m.body_subtree_mass[b];
        d.subtree_com[b] = if total < MIN_VAL { d.xipos[b] } else { scale(d.subtree_com[b], 1.0 / total) };
    }

    for b in 1..m.nbody {
        let c = d.subtree_com[m.body_root[b]];
        let r = &d.ximat[b];
        let i = m.body_inertia[b];
        // I_world = R diag(i) Rᵀ, then the parallel-axis shift to c.
        let mut inertia = [0.0; 6];
        let idx = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];
        for (k, &(row, col)) in idx.iter().enumerate() {
            inertia[k] = (0..3).map(|a| r[3 * row + a] * i[a] * r[3 * col + a]).sum();
        }
        let mass = m.body_mass[b];
        let off = sub(d.xipos[b], c);
        let sq = dot(off, off);
        inertia[0] += mass * (sq - off[0] * off[0]);
        inertia[1] += mass * (sq - off[1] * off[1]);
        inertia[2] += mass * (sq - off[2] * off[2]);
        inertia[3] -= mass * off[0] * off[1];
        inertia[4] -= mass * off[0] * off[2];
        inertia[5] -= mass * off[1] * off[2];
        d.cinert[b] =
            [inertia[0], inertia[1], inertia[2], inertia[3], inertia[4], inertia[5], mass * off[0], mass * off[1], mass * off[2], mass];
    }

    for j in 0..m.jnt_type.len() {
        let b = m.jnt_body[j];
        let c = d.subtree_com[m.body_root[b]];
        let dof = m.jnt_dofadr[j];
        let turn = |axis: V3, anchor: V3| -> V6 {
            let lin = cross(axis, sub(c, anchor));
            [axis[0], axis[1], axis[2], lin[0], lin[1], lin[2]]
        };
        match m.jnt_type[j] {
            JointType::Free => {
                for k in 0..3 {
                    let mut e = [0.0; 6];
                    e[3 + k] = 1.0;
                    d.cdof[dof + k] = e;
                    // The rotational dofs turn about the body's own axes.
                    d.cdof[dof + 3 + k] = turn(column(&d.xmat[b], k), d.xanchor[j]);
                }
            }
            JointType::Hinge => d.cdof[dof] = turn(d.xaxis[j], d.xanchor[j]),
            JointType::Slide => {
                let a = d.xaxis[j];
                d.cdof[dof] = [0.0, 0.0, 0.0, a[0], a[1], a[2]];
            }
            JointType::Ball => unreachable!("rejected by NativeModel::new"),
        }
    }
}

/// The translational Jacobian (`3 × nv`, row-major into `jac`) of the point `p` fixed to body `b`:
/// column `i` is `cdof_lin + cdof_ang × (p − c)` for the dofs `b` hangs from, 0 elsewhere.
pub(crate) fn point_jacobian(m: &NativeModel, cdof: &[V6], subtree_com: &[V3], b: usize, p: V3, jac: &mut [f64]) {
    let nv = m.nv;
    jac[..3 * nv].fill(0.0);
    let offset = sub(p, subtree_com[m.body_root[b]]);
    let mut dof = m.body_last_dof[b];
    while let Some(i) = dof {
        let c = &cdof[i];
        let v = add([c[3], c[4], c[5]], cross([c[0], c[1], c[2]], offset));
        for k in 0..3 {
            jac[k * nv + i] = v[k];
        }
        dof = m.dof_parent[i];
    }
}
