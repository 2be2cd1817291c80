//! Time integration (MuJoCo's `mj_Euler`, `mj_RungeKutta`, `mj_integratePos`).
//!
//! - **Euler**: `v⁺ = v + h (M + h·diag(damping))⁻¹ (qfrc_smooth + qfrc_constraint)`, then
//!   `q⁺ = q ⊕ h v⁺`: joint damping is implicit, everything else explicit.
//! - **RK4** (tableau `a = (½, ½, 1)`, `b = (⅙, ⅓, ⅓, ⅙)`): each stage is a full forward pass
//!   (collision and constraint solve included) at `q₀ ⊕ aᵢ h kᵢ₋₁`, `v₀ + aᵢ h accᵢ₋₁`; then
//!   `v⁺ = v₀ + h Σ bᵢ accᵢ` and `q⁺ = q₀ ⊕ h Σ bᵢ kᵢ`. The position rate `kᵢ` is the stage's
//!   velocity, except a free joint's rotation, which MuJoCo 4 integrates by Runge–Kutta–Munthe-Kaas:
//!   with `Θ = aᵢ h kᵢ₋₁` the stage's rotation vector and `θ = |Θ|`,
//!   `kᵢ = ωᵢ + ½ Θ × ωᵢ + c(θ) Θ × (Θ × ωᵢ)`, `c = (1 − (θ/2) cot(θ/2)) / θ²`
//!   (the inverse differential of the exponential map).
//!
//! `⊕` adds slide and hinge rates, moves a free joint's position by its world-frame velocity and
//! turns its quaternion by the body-frame angular velocity (then normalises it).
//! After a step the derived quantities (frames, contacts, forces) are those of the last forward
//! pass, as MuJoCo leaves them: the start of the step for Euler, the fourth stage for RK4.

use super::data::NativeData;
use super::mass_matrix::{factor, solve};
use super::math::*;
use super::model::NativeModel;
use crate::model::JointType;

/// `qpos ← qpos ⊕ h·vel`.
pub(crate) fn integrate_pos(m: &NativeModel, qpos: &mut [f64], vel: &[f64], h: f64) {
    for j in 0..m.jnt_type.len() {
        let (a, v) = (m.jnt_qposadr[j], m.jnt_dofadr[j]);
        match m.jnt_type[j] {
            JointType::Free => {
                for k in 0..3 {
                    qpos[a + k] += h * vel[v + k];
                }
                let q = quat_integrate([qpos[a + 3], qpos[a + 4], qpos[a + 5], qpos[a + 6]], [vel[v + 3], vel[v + 4], vel[v + 5]], h);
                qpos[a + 3..a + 7].copy_from_slice(&q);
            }
            JointType::Slide | JointType::Hinge => qpos[a] += h * vel[v],
            JointType::Ball => unreachable!("rejected by NativeModel::new"),
        }
    }
}

/// Semi-implicit Euler after a forward pass.
pub(crate) fn euler(m: &NativeModel, d: &mut NativeData) {
    let nv = m.nv;
    let h = m.timestep;
    if m.eulerdamp && m.dof_damping.iter().any(|b| *b != 0.0) {
        d.qld_damped.copy_from_slice(&d.qm);
        for i in 0..nv {
            d.qld_damped[i * nv + i] += h * m.dof_damping[i];
        }
        factor(m, &mut d.qld_damped, &mut d.qld_damped_inv_d);
        for i in 0..nv {
            d.tmp[i] = d.qfrc_smooth[i] + d.qfrc_constraint[i];
        }
        solve(m, &d.qld_damped, &d.qld_damped_inv_d, &mut d.tmp);
    } else {
        d.tmp.copy_from_slice(&d.qacc);
    }
    for i in 0..nv {
        d.qvel[i] += h * d.tmp[i];
    }
    integrate_pos(m, &mut d.qpos, &d.qvel, h);
}

/// `c(θ) = (1 − (θ/2) cot(θ/2)) / θ²`, by its series near 0.
fn munthe_kaas_factor(theta: f64) -> f64 {
    if theta < 1e-3 {
        let t2 = theta * theta;
        1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
    } else {
        let half = 0.5 * theta;
        (1.0 - half / half.tan()) / (theta * theta)
    }
}

/// Classic fourth-order Runge–Kutta after a forward pass at the start of the step; `forward`
/// evaluates a stage.
pub(crate) fn runge_kutta(m: &NativeModel, d: &mut NativeData, mut forward: impl FnMut(&NativeModel, &mut NativeData)) {
    const A: [f64; 3] = [0.5, 0.5, 1.0];
    const B: [f64; 4] = [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0];
    let nv = m.nv;
    let h = m.timestep;
    d.rk.qpos0.copy_from_slice(&d.qpos);
    d.rk.qvel0.copy_from_slice(&d.qvel);
    d.rk.rate[0].copy_from_slice(&d.qvel);
    d.rk.acc[0].copy_from_slice(&d.qacc);
    for i in 1..4 {
        let a = A[i - 1];
        d.qpos.copy_from_slice(&d.rk.qpos0);
        integrate_pos(m, &mut d.qpos, &d.rk.rate[i - 1], a * h);
        for k in 0..nv {
            d.qvel[k] = d.rk.qvel0[k] + a * h * d.rk.acc[i - 1][k];
        }
        forward(m, d);
        let (done, rest) = d.rk.rate.split_at_mut(i);
        let rate = &mut rest[0];
        rate.copy_from_slice(&d.qvel);
        d.rk.acc[i].copy_from_slice(&d.qacc);
        for j in 0..m.jnt_type.len() {
            if m.jnt_type[j] != JointType::Free {
                continue;
            }
            let v = m.jnt_dofadr[j] + 3;
            let prev = &done[i - 1];
            let big_theta = [a * h * prev[v], a * h * prev[v + 1], a * h * prev[v + 2]];
            let omega = [rate[v], rate[v + 1], rate[v + 2]];
            let c = munthe_kaas_factor(norm(big_theta));
            let once = cross(big_theta, omega);
            let twice = cross(big_theta, once);
            for k in 0..3 {
                rate[v + k] = omega[k] + 0.5 * once[k] + c * twice[k];
            }
        }
    }
    for k in 0..nv {
        d.rk.combined[k] = (0..4).map(|i| B[i] * d.rk.acc[i][k]).sum();
    }
    for k in 0..nv {
        d.qvel[k] = d.rk.qvel0[k] + h * d.rk.combined[k];
    }
    for k in 0..nv {
        d.rk.combined[k] = (0..4).map(|i| B[i] * d.rk.rate[i][k]).sum();
    }
    d.qpos.copy_from_slice(&d.rk.qpos0);
    integrate_pos(m, &mut d.qpos, &d.rk.combined, h);
}
