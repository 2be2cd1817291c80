//! MuJoCo's `body_invweight0` and `dof_invweight0`: diagonal approximations of the inverse
//! inertia seen by a constraint, computed once at `qpos0` (MuJoCo's `mj_setConst`) from a model
//! that `model.rs` has built, and the mean inertia that scales the solver's tolerance.
//!
//! For a body with `J` the Jacobian of its centre of mass (translation rows `Jp`, rotation rows
//! `Jr`): `[tr(Jp M⁻¹ Jpᵀ)/3, tr(Jr M⁻¹ Jrᵀ)/3]`, zero for bodies welded to the world. For a dof:
//! `(M⁻¹)ᵢᵢ` of a slide or hinge; a free joint's three translations share the mean of their
//! diagonal block, and so do its three rotations.

use super::data::NativeData;
use super::kinematics::{com_pos, kinematics, point_jacobian};
use super::mass_matrix::{composite_rigid_body, factor, solve};
use super::math::MIN_VAL;
use super::model::NativeModel;
use crate::error::{Error, Result};
use crate::model::JointType;

/// Fills `m.body_invweight0`, `m.dof_invweight0` and `m.mean_inertia`. A dof with no inertia at
/// `qpos0` (a joint moving massless bodies, without armature) is an error naming it: `M` would
/// not be invertible.
pub(crate) fn set_invweight0(m: &mut NativeModel) -> Result<()> {
    let nv = m.nv;
    let mut d = NativeData::new(m);
    kinematics(m, &mut d);
    com_pos(m, &mut d);
    composite_rigid_body(m, &mut d);
    if let Some(i) = (0..nv).find(|&i| !d.qm[i * nv + i].is_finite() || d.qm[i * nv + i] <= MIN_VAL) {
        let joint = (0..m.jnt_dofadr.len()).rev().find(|&j| m.jnt_dofadr[j] <= i).map_or("?", |j| m.jnt_name[j].as_str());
        return Err(Error::Model {
            what: m.name.clone(),
            reason: format!(
                "dof {i} (joint `{joint}`) has inertia {} at qpos0, expected a finite value above {MIN_VAL:e}: \
                 the bodies it moves and its armature give it no inertia",
                d.qm[i * nv + i]
            ),
        });
    }
    m.mean_inertia = if nv == 0 { 1.0 } else { (0..nv).map(|i| d.qm[i * nv + i]).sum::<f64>() / nv as f64 };
    let (mut ld, mut inv_d) = (d.qm.clone(), vec![0.0; nv]);
    factor(m, &mut ld, &mut inv_d);
    let mut column = vec![0.0; nv];
    // (J M⁻¹ Jᵀ)ₖₖ for the rows of `jac` (k × nv).
    let diag_of = |rows: &[f64], k: usize, column: &mut Vec<f64>| -> Vec<f64> {
        (0..k)
            .map(|r| {
                let row = &rows[r * nv..(r + 1) * nv];
                column.copy_from_slice(row);
                solve(m, &ld, &inv_d, column);
                row.iter().zip(column.iter()).map(|(a, b)| a * b).sum()
            })
            .collect()
    };
    let mut body = vec![[0.0; 2]; m.nbody];
    let mut jac = vec![0.0; 6 * nv];
    for b in 1..m.nbody {
        if m.body_dof_count[m.body_weld[b]] == 0 {
            continue;
        }
        point_jacobian(m, &d.cdof, &d.subtree_com, b, d.xipos[b], &mut jac[..3 * nv]);
        jac[3 * nv..].fill(0.0);
        let mut dof = m.body_last_dof[b];
        while let Some(i) = dof {
            for k in 0..3 {
                jac[(3 + k) * nv + i] = d.cdof[i][k];
            }
            dof = m.dof_parent[i];
        }
        let a = diag_of(&jac, 6, &mut column);
        body[b] = [(a[0] + a[1] + a[2]) / 3.0, (a[3] + a[4] + a[5]) / 3.0];
    }
    let mut dofs = vec![0.0; nv];
    for j in 0..m.jnt_type.len() {
        let start = m.jnt_dofadr[j];
        let count = m.jnt_type[j].nv();
        let mut unit = vec![0.0; count * nv];
        for k in 0..count {
            unit[k * nv + start + k] = 1.0;
        }
        let a = diag_of(&unit, count, &mut column);
        match m.jnt_type[j] {
            JointType::Free => {
                let (t, r) = ((a[0] + a[1] + a[2]) / 3.0, (a[3] + a[4] + a[5]) / 3.0);
                dofs[start..start + 3].fill(t);
                dofs[start + 3..start + 6].fill(r);
            }
            JointType::Ball => dofs[start..start + 3].fill((a[0] + a[1] + a[2]) / 3.0),
            JointType::Slide | JointType::Hinge => dofs[start] = a[0],
        }
    }
    m.body_invweight0 = body;
    m.dof_invweight0 = dofs;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Model;
    use crate::task_id::TaskId;

    /// A joint whose bodies have no mass and no armature makes `M` singular at `qpos0`: the
    /// constants cannot be computed, and the error names the joint.
    #[test]
    fn a_dof_without_inertia_is_refused_by_name() {
        let mut model = Model::builtin(TaskId::Hopper).unwrap();
        let c = &mut model.companion;
        let foot = c.body.iter().position(|b| b.name == "foot").unwrap();
        (c.body[foot].mass, c.body[foot].inertia) = (0.0, [0.0; 3]);
        c.joint.iter_mut().find(|j| j.name == "foot_joint").unwrap().armature = 0.0;
        let mut m = NativeModel::new(&model).unwrap();
        let err = set_invweight0(&mut m).unwrap_err().to_string();
        assert!(err.contains("dof 5 (joint `foot_joint`) has inertia 0"), "{err}");
    }
}
