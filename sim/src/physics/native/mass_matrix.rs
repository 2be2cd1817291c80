//! The joint-space mass matrix by the composite-rigid-body algorithm (MuJoCo's `mj_crb`), its
//! factorisation `M = Lᵀ D L` along the dof tree (`mj_factorM`), and solves with it.
//!
//! `M[i][j] = cdof_iᵀ · CRB(body_i) · cdof_j` for `j` an ancestor dof of `i` (and 0 otherwise),
//! where `CRB(b)` is the spatial inertia of everything at or below body `b`; armature is added on
//! the diagonal. Because `L` has the sparsity of the dof tree (row `i` is non-zero only at `i`'s
//! ancestors), factorising and solving cost `O(nv · depth)`, not `O(nv³)`.
//! Matrices are dense `nv × nv` row-major; only the lower triangle is read.

use super::data::NativeData;
use super::math::{dot6, inertia_mul};
use super::model::NativeModel;

/// `M` into `d.qm`, from `d.cinert` and `d.cdof`.
pub(crate) fn composite_rigid_body(m: &NativeModel, d: &mut NativeData) {
    let nv = m.nv;
    for b in 0..m.nbody {
        d.crb[b] = d.cinert[b];
    }
    for b in (1..m.nbody).rev() {
        let p = m.body_parent[b];
        if p != 0 {
            let child = d.crb[b];
            for (acc, c) in d.crb[p].iter_mut().zip(child) {
                *acc += c;
            }
        }
    }
    d.qm.fill(0.0);
    for i in 0..nv {
        let force = inertia_mul(&d.crb[m.dof_body[i]], &d.cdof[i]);
        let row = &mut d.qm[i * nv..(i + 1) * nv];
        row[i] = dot6(&d.cdof[i], &force) + m.dof_armature[i];
        for &k in m.ancestors(i) {
            row[k] = dot6(&d.cdof[k], &force);
        }
    }
}

/// Factorises the matrix `a` (lower triangle, tree sparsity) in place into `Lᵀ D L`: `D` on the
/// diagonal, the unit lower `L` below it; `inv_d` gets `1 / D`. As MuJoCo's `mj_factorI` (read to
/// settle the rounding), `L` is scaled by `1 / D` rather than divided by `D`, and the solves
/// multiply by it.
pub(crate) fn factor(m: &NativeModel, a: &mut [f64], inv_d: &mut [f64]) {
    let nv = m.nv;
    for k in (0..nv).rev() {
        let (above, rest) = a.split_at_mut(k * nv);
        let row_k = &mut rest[..nv];
        let inv_dk = 1.0 / row_k[k];
        inv_d[k] = inv_dk;
        let ancestors = m.ancestors(k);
        for (n, &i) in ancestors.iter().enumerate() {
            let scale = row_k[i] * inv_dk;
            // Row i gets −scale × row k on i's ancestors and i itself: those are exactly the
            // ancestors of k from i upwards.
            let row_i = &mut above[i * nv..(i + 1) * nv];
            row_i[i] -= scale * row_k[i];
            for &j in &ancestors[n + 1..] {
                row_i[j] -= scale * row_k[j];
            }
            row_k[i] = scale;
        }
    }
}

/// Solves `(Lᵀ D L) x = x` in place with the factor and `1 / D` from [`factor`].
pub(crate) fn solve(m: &NativeModel, ld: &[f64], inv_d: &[f64], x: &mut [f64]) {
    let nv = m.nv;
    solve_transposed_factor(m, ld, x);
    for (v, s) in x.iter_mut().zip(inv_d) {
        *v *= s;
    }
    // L x = z, from the root down.
    for k in 0..nv {
        let row = &ld[k * nv..(k + 1) * nv];
        let mut v = x[k];
        for &i in m.ancestors(k) {
            v -= row[i] * x[i];
        }
        x[k] = v;
    }
}

/// Half of a solve, `x ← D^{-1/2} L⁻ᵀ x`, with `inv_sqrt_d[k] = 1 / √D[k]`: for `y = D^{-1/2} L⁻ᵀ a`
/// and `z` alike from `b`, `y · z = aᵀ M⁻¹ b`, which is how the dual's `J M⁻¹ Jᵀ` is built at half
/// the cost of full solves (and exactly symmetric).
pub(crate) fn half_solve(m: &NativeModel, ld: &[f64], inv_sqrt_d: &[f64], x: &mut [f64]) {
    solve_transposed_factor(m, ld, x);
    for (v, s) in x.iter_mut().zip(inv_sqrt_d) {
        *v *= s;
    }
}

/// `Lᵀ z = x` in place, from the leaves up (skipping zeros, so a sparse `x` costs only its dofs'
/// ancestors).
fn solve_transposed_factor(m: &NativeModel, ld: &[f64], x: &mut [f64]) {
    let nv = m.nv;
    for k in (0..nv).rev() {
        let xk = x[k];
        if xk != 0.0 {
            let row = &ld[k * nv..(k + 1) * nv];
            for &i in m.ancestors(k) {
                x[i] -= row[i] * xk;
            }
        }
    }
}

/// `y = M x` with `M`'s lower triangle (tree sparsity) in `qm`.
pub(crate) fn mul(m: &NativeModel, qm: &[f64], x: &[f64], y: &mut [f64]) {
    let nv = m.nv;
    for i in 0..nv {
        y[i] = qm[i * nv + i] * x[i];
    }
    for i in 0..nv {
        let row = &qm[i * nv..(i + 1) * nv];
        let xi = x[i];
        let mut yi = 0.0;
        for &k in m.ancestors(i) {
            let a = row[k];
            yi += a * x[k];
            y[k] += a * xi;
        }
        y[i] += yi;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Model;
    use crate::task_id::TaskId;

    /// A value in (−1, 1) that varies with `i` (no generator needed for a fixed test input).
    fn wobble(i: usize) -> f64 {
        (i as f64 * 12.9898).sin()
    }

    /// On Humanoid's dof tree, with `M = Lᵀ D L` built from a known `L` and `D`, the half solves
    /// of two vectors dot to `aᵀ M⁻¹ b` as the full solve gives it.
    #[test]
    fn half_solves_dot_to_the_full_solve() {
        let m = NativeModel::new(&Model::builtin(TaskId::Humanoid).unwrap()).unwrap();
        let nv = m.nv;
        let mut l = vec![0.0; nv * nv];
        let d: Vec<f64> = (0..nv).map(|k| 0.5 + wobble(k).abs()).collect();
        for k in 0..nv {
            l[k * nv + k] = 1.0;
            for &i in m.ancestors(k) {
                l[k * nv + i] = 0.3 * wobble(k * nv + i);
            }
        }
        // M[i][j] = Σ_k L[k][i] D[k] L[k][j].
        let mut qm = vec![0.0; nv * nv];
        for i in 0..nv {
            for j in 0..nv {
                qm[i * nv + j] = (0..nv).map(|k| l[k * nv + i] * d[k] * l[k * nv + j]).sum();
            }
        }
        let (mut ld, mut inv_d) = (qm.clone(), vec![0.0; nv]);
        factor(&m, &mut ld, &mut inv_d);
        let inv_sqrt_d: Vec<f64> = (0..nv).map(|k| 1.0 / ld[k * nv + k].sqrt()).collect();
        let a: Vec<f64> = (0..nv).map(|i| wobble(100 + i)).collect();
        // A sparse right-hand side, as a constraint row is.
        let b: Vec<f64> = (0..nv).map(|i| if i % 3 == 0 { wobble(200 + i) } else { 0.0 }).collect();
        let (mut ya, mut yb, mut minv_b) = (a.clone(), b.clone(), b.clone());
        half_solve(&m, &ld, &inv_sqrt_d, &mut ya);
        half_solve(&m, &ld, &inv_sqrt_d, &mut yb);
        solve(&m, &ld, &inv_d, &mut minv_b);
        let half: f64 = ya.iter().zip(&yb).map(|(x, y)| x * y).sum();
        let full: f64 = a.iter().zip(&minv_b).map(|(x, y)| x * y).sum();
        let scale = a.iter().zip(&minv_b).map(|(x, y)| (x * y).abs()).sum::<f64>();
        println!("half solves against the full solve: {:.1e} of the scale", (half - full).abs() / scale);
        assert!((half - full).abs() <= 1e-14 * scale, "half {half}, full {full}");
        // And the factor is the one M was built from.
        for k in 0..nv {
            assert!((ld[k * nv + k] - d[k]).abs() <= 1e-13 * d[k], "D[{k}]");
        }
    }
}
