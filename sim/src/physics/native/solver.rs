//! The constraint solve: MuJoCo's convex problem in its reduced primal form, minimised by Newton's
//! method with an exact line search (MuJoCo's `mj_solNewton`, driven to convergence).
//!
//! Over the joint acceleration `x`, minimise
//! `cost(x) = ½ (x − a₀)ᵀ M (x − a₀) + Σᵢ sᵢ(Jᵢ x − arefᵢ)`, with `a₀ = qacc_smooth` and per row
//! - inequality rows (limits, contact normals, pyramid edges): `s(y) = ½ D y²` for `y < 0`, else 0;
//! - friction loss with bound `F` (a Huber cost): `s(y) = ½ D y²` for `|y| < R F`, else `F |y| − ½ R F²`.
//!
//! The cost is convex and piecewise quadratic, so its minimiser is unique; the constraint force is
//! `f = −s'(y)` and `M x = qfrc_smooth + Jᵀ f`. Every solver converged on this problem gives
//! MuJoCo's forces (its PGS on Humanoid included, which solves the dual of the same problem).
//! Newton's step solves `H p = −g` with `H = M + Σ_quadratic Dᵢ Jᵢᵀ Jᵢ`; the line search finds the
//! exact minimum of the piecewise quadratic along `p`. Once the active set is right, one step
//! lands on the minimiser.

use super::data::{NativeData, RowKind};
use super::mass_matrix;
use super::model::NativeModel;

/// Tolerance on the scaled gradient `|g| / (mean inertia · nv)` (MuJoCo stops at its 1e-8).
const GRADIENT_TOLERANCE: f64 = 1e-13;
/// Newton iterations at most (MuJoCo's default cap; convergence takes 1–4 here).
const MAX_ITERATIONS: usize = 100;

/// The row's cost `s(y)`, its derivative `s'(y)`, and whether it is in a quadratic zone.
#[inline]
fn row_cost(kind: RowKind, y: f64, d: f64, r: f64, bound: f64) -> (f64, f64, bool) {
    match kind {
        RowKind::FrictionLoss => {
            let edge = r * bound;
            if y.abs() < edge {
                (0.5 * d * y * y, d * y, true)
            } else {
                (bound * y.abs() - 0.5 * r * bound * bound, bound * y.signum(), false)
            }
        }
        _ => {
            if y < 0.0 {
                (0.5 * d * y * y, d * y, true)
            } else {
                (0.0, 0.0, false)
            }
        }
    }
}

/// The cost at `x` (the smooth part from `m_dx = M (x − a₀)` and `x − a₀`).
fn cost_at(m: &NativeModel, d: &mut NativeData, x: &[f64]) -> f64 {
    let nv = m.nv;
    let s = &mut d.solver;
    for i in 0..nv {
        d.tmp[i] = x[i] - d.qacc_smooth[i];
    }
    mass_matrix::mul(m, &d.qm, &d.tmp, &mut s.m_x);
    let mut cost = 0.5 * (0..nv).map(|i| d.tmp[i] * s.m_x[i]).sum::<f64>();
    let rows = &d.rows;
    for r in 0..rows.n {
        let y = (0..nv).map(|i| rows.jac[r * nv + i] * x[i]).sum::<f64>() - rows.aref[r];
        cost += row_cost(rows.kind[r], y, rows.d[r], rows.r[r], rows.frictionloss[r]).0;
    }
    cost
}

/// Solves for `d.qacc`, `d.rows.force` and `d.qfrc_constraint` (with `d.qm`, `d.qld`,
/// `d.qacc_smooth` and `d.qfrc_smooth` current), starting from the cheaper of `qacc_warmstart`
/// and `qacc_smooth`.
pub(crate) fn solve(m: &NativeModel, d: &mut NativeData) {
    let nv = m.nv;
    let n = d.rows.n;
    d.solver.iterations = 0;
    if n == 0 {
        d.qacc.copy_from_slice(&d.qacc_smooth);
        d.qfrc_constraint.fill(0.0);
        return;
    }
    // Warm start.
    let mut x = std::mem::take(&mut d.qacc);
    let warm = std::mem::take(&mut d.qacc_warmstart);
    x.copy_from_slice(&d.qacc_smooth);
    let cost_smooth = cost_at(m, d, &x);
    let cost_warm = cost_at(m, d, &warm);
    if cost_warm < cost_smooth {
        x.copy_from_slice(&warm);
    }
    d.qacc_warmstart = warm;

    let scale = 1.0 / (m.mean_inertia * nv.max(1) as f64);
    for _ in 0..MAX_ITERATIONS {
        d.solver.iterations += 1;
        // Residuals, the gradient and the Hessian at x.
        let s = &mut d.solver;
        s.jar.clear();
        for r in 0..n {
            s.jar.push((0..nv).map(|i| d.rows.jac[r * nv + i] * x[i]).sum::<f64>() - d.rows.aref[r]);
        }
        for i in 0..nv {
            d.tmp[i] = x[i] - d.qacc_smooth[i];
        }
        mass_matrix::mul(m, &d.qm, &d.tmp, &mut s.grad);
        // H starts as M (full lower triangle from the tree-sparse one).
        s.hessian.fill(0.0);
        for i in 0..nv {
            s.hessian[i * nv + i] = d.qm[i * nv + i];
            let mut j = m.dof_parent[i];
            while let Some(k) = j {
                s.hessian[i * nv + k] = d.qm[i * nv + k];
                j = m.dof_parent[k];
            }
        }
        for r in 0..n {
            let (_, slope, quadratic) = row_cost(d.rows.kind[r], s.jar[r], d.rows.d[r], d.rows.r[r], d.rows.frictionloss[r]);
            let row = &d.rows.jac[r * nv..(r + 1) * nv];
            if slope != 0.0 {
                for i in 0..nv {
                    s.grad[i] += row[i] * slope;
                }
            }
            if quadratic {
                let dr = d.rows.d[r];
                for i in 0..nv {
                    if row[i] == 0.0 {
                        continue;
                    }
                    let a = dr * row[i];
                    for k in 0..=i {
                        s.hessian[i * nv + k] += a * row[k];
                    }
                }
            }
        }
        let gnorm = s.grad.iter().map(|g| g * g).sum::<f64>().sqrt();
        if gnorm * scale < GRADIENT_TOLERANCE {
            break;
        }
        // Newton direction.
        if !cholesky(&mut s.hessian, nv) {
            break; // cannot happen for a positive definite M; keep the current point
        }
        for i in 0..nv {
            s.search[i] = -s.grad[i];
        }
        cholesky_solve(&s.hessian, nv, &mut s.search);
        let alpha = line_search(m, d, &x);
        if alpha <= 0.0 {
            break;
        }
        let s = &d.solver;
        let mut moved = false;
        for i in 0..nv {
            let step = alpha * s.search[i];
            moved |= (x[i] + step) != x[i];
            x[i] += step;
        }
        if !moved {
            break;
        }
    }

    // Forces at the solution.
    let rows = &mut d.rows;
    d.qfrc_constraint.fill(0.0);
    for r in 0..n {
        let y = (0..nv).map(|i| rows.jac[r * nv + i] * x[i]).sum::<f64>() - rows.aref[r];
        let f = -row_cost(rows.kind[r], y, rows.d[r], rows.r[r], rows.frictionloss[r]).1;
        rows.force[r] = f;
        if f != 0.0 {
            for i in 0..nv {
                d.qfrc_constraint[i] += rows.jac[r * nv + i] * f;
            }
        }
    }
    d.qacc = x;
}

/// The exact minimiser along `d.solver.search` from `x` of the piecewise-quadratic cost: the
/// root of its derivative, which is piecewise linear and non-decreasing in the step length.
fn line_search(m: &NativeModel, d: &mut NativeData, x: &[f64]) -> f64 {
    let nv = m.nv;
    let s = &mut d.solver;
    let rows = &d.rows;
    mass_matrix::mul(m, &d.qm, &s.search, &mut s.m_search);
    let p_m_p: f64 = (0..nv).map(|i| s.search[i] * s.m_search[i]).sum();
    // d/dα of the smooth part at α = 0: pᵀ M (x − a₀).
    let smooth_slope: f64 = (0..nv).map(|i| s.m_search[i] * (x[i] - d.qacc_smooth[i])).sum();
    s.jp.clear();
    for r in 0..rows.n {
        s.jp.push((0..nv).map(|i| rows.jac[r * nv + i] * s.search[i]).sum());
    }
    let derivative = |alpha: f64, jar: &[f64], jp: &[f64]| -> f64 {
        let mut g = alpha * p_m_p + smooth_slope;
        for r in 0..rows.n {
            if jp[r] != 0.0 {
                g += jp[r] * row_cost(rows.kind[r], jar[r] + alpha * jp[r], rows.d[r], rows.r[r], rows.frictionloss[r]).1;
            }
        }
        g
    };
    let at_zero = derivative(0.0, &s.jar, &s.jp);
    if at_zero >= 0.0 {
        return 0.0;
    }
    // Breakpoints: where a row enters or leaves a zone.
    s.breaks.clear();
    for r in 0..rows.n {
        let (y, q) = (s.jar[r], s.jp[r]);
        if q == 0.0 {
            continue;
        }
        let mut add = |target: f64| {
            let a = (target - y) / q;
            if a > 0.0 && a.is_finite() {
                s.breaks.push(a);
            }
        };
        match rows.kind[r] {
            RowKind::FrictionLoss => {
                let edge = rows.r[r] * rows.frictionloss[r];
                add(edge);
                add(-edge);
            }
            _ => add(0.0),
        }
    }
    s.breaks.sort_unstable_by(f64::total_cmp);
    let (mut lo, mut g_lo) = (0.0, at_zero);
    for k in 0..s.breaks.len() {
        let hi = s.breaks[k];
        if hi <= lo {
            continue;
        }
        let g_hi = derivative(hi, &s.jar, &s.jp);
        if g_hi >= 0.0 {
            // Linear between lo and hi: interpolate the root.
            return if g_hi == g_lo { hi } else { lo + (hi - lo) * (-g_lo) / (g_hi - g_lo) };
        }
        (lo, g_lo) = (hi, g_hi);
    }
    // Past the last breakpoint the derivative is one line: its slope from one more evaluation.
    let g_next = derivative(lo + 1.0, &s.jar, &s.jp);
    if g_next <= g_lo {
        return lo; // flat (cannot happen with M positive definite)
    }
    lo + (-g_lo) / (g_next - g_lo)
}

/// In-place Cholesky `A = L Lᵀ` of the lower triangle of the `n × n` row-major `a`; false if `A`
/// is not positive definite.
pub(crate) fn cholesky(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut diag = a[j * n + j];
        for k in 0..j {
            diag -= a[j * n + k] * a[j * n + k];
        }
        if diag <= 0.0 || !diag.is_finite() {
            return false;
        }
        let diag = diag.sqrt();
        a[j * n + j] = diag;
        for i in j + 1..n {
            let mut v = a[i * n + j];
            for k in 0..j {
                v -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = v / diag;
        }
    }
    true
}

/// Solves `L Lᵀ x = b` in place with the factor from [`cholesky`].
pub(crate) fn cholesky_solve(l: &[f64], n: usize, x: &mut [f64]) {
    for i in 0..n {
        let mut v = x[i];
        for k in 0..i {
            v -= l[i * n + k] * x[k];
        }
        x[i] = v / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut v = x[i];
        for k in i + 1..n {
            v -= l[k * n + i] * x[k];
        }
        x[i] = v / l[i * n + i];
    }
}
