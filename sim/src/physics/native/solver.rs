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
//! the same forces; this one serves the models that ask for Newton (or CG), while a model that
//! asks for PGS gets MuJoCo's PGS (`pgs.rs`), which stops where MuJoCo's stops.
//! Newton's step solves `H p = −g` with `H = M + Σ_quadratic Dᵢ Jᵢᵀ Jᵢ`; the line search finds the
//! exact minimum of the piecewise quadratic along `p`. Once the active set is right, one step
//! lands on the minimiser.

use super::data::{NativeData, RowKind, Rows};
use super::mass_matrix;
use super::model::NativeModel;

/// Tolerance on the scaled gradient `|g| / (mean inertia · nv)` (MuJoCo stops at its 1e-8).
const GRADIENT_TOLERANCE: f64 = 1e-13;
/// When the line search finds no descent, the point counts as converged only if its scaled
/// gradient is below MuJoCo's own tolerance.
const NO_DESCENT_TOLERANCE: f64 = 1e-8;
/// Newton iterations at most (MuJoCo's default cap; convergence takes 1–4 here).
const MAX_ITERATIONS: usize = 100;

/// How a constraint solve ended: its iterations (Newton steps, or PGS sweeps), and whether it
/// converged (rather than stopping at the iteration cap, a failed factorisation or a non-finite
/// value).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct SolveReport {
    pub iterations: usize,
    pub converged: bool,
}

/// Work space of the Newton solver, sized once from the model (nothing in it carries from one
/// solve to the next).
#[derive(Clone, Debug)]
pub(crate) struct NewtonScratch {
    /// Hessian and its Cholesky factor (`nv × nv`).
    hessian: Vec<f64>,
    grad: Vec<f64>,
    search: Vec<f64>,
    m_search: Vec<f64>,
    /// Scratch for the warm start's `M (x − a₀)`.
    m_x: Vec<f64>,
    /// `J·x − aref` and `J·search` per row (`jp` and `m_x` also hold the warm-start candidate's
    /// `J·x − aref` and `M (x − a₀)` while the start is chosen).
    jar: Vec<f64>,
    jp: Vec<f64>,
    /// Each row's zone at the current and at the previous point.
    zone: Vec<Zone>,
    previous_zone: Vec<Zone>,
    /// `M (x − a₀)` at the current point.
    m_dx: Vec<f64>,
    /// Line-search breakpoints.
    breaks: Vec<f64>,
    /// The rows in a quadratic zone.
    active: Vec<usize>,
    /// `M⁻¹ Jᵣᵀ` per row (`n × nv`), and whether it is computed yet in this solve.
    minv_jt: Vec<f64>,
    minv_jt_ready: Vec<bool>,
    /// The Woodbury step's right-hand side over the active rows.
    woodbury: Vec<f64>,
}

impl NewtonScratch {
    /// Buffers for `m`'s most rows, so that a solve never allocates.
    pub(crate) fn new(m: &NativeModel) -> Self {
        let (nv, rows) = (m.nv, m.max_rows);
        Self {
            hessian: vec![0.0; nv * nv],
            grad: vec![0.0; nv],
            search: vec![0.0; nv],
            m_search: vec![0.0; nv],
            m_x: vec![0.0; nv],
            jar: Vec::with_capacity(rows),
            jp: Vec::with_capacity(rows),
            zone: Vec::with_capacity(rows),
            previous_zone: Vec::with_capacity(rows),
            m_dx: vec![0.0; nv],
            breaks: Vec::with_capacity(4 * rows + 4),
            active: Vec::with_capacity(rows),
            minv_jt: Vec::with_capacity(rows * nv),
            minv_jt_ready: Vec::with_capacity(rows),
            woodbury: Vec::with_capacity(nv),
        }
    }
}

/// Which piece of a row's cost `y` is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Zone {
    /// `½ D y²`.
    Quadratic,
    /// Zero (an inequality row not pressed).
    Free,
    /// Friction loss at its bound, `F |y| − ½ R F²`, on the positive or negative side.
    Above,
    Below,
}

/// The row's cost `s(y)`, its derivative `s'(y)`, and its zone.
#[inline]
pub(crate) fn row_cost(kind: RowKind, y: f64, d: f64, r: f64, bound: f64) -> (f64, f64, Zone) {
    match kind {
        RowKind::FrictionLoss => {
            let edge = r * bound;
            if y.abs() < edge {
                (0.5 * d * y * y, d * y, Zone::Quadratic)
            } else {
                (bound * y.abs() - 0.5 * r * bound * bound, bound * y.signum(), if y > 0.0 { Zone::Above } else { Zone::Below })
            }
        }
        _ => {
            if y < 0.0 {
                (0.5 * d * y * y, d * y, Zone::Quadratic)
            } else {
                (0.0, 0.0, Zone::Free)
            }
        }
    }
}

/// `J_r · v` over row `r`'s columns.
#[inline]
pub(crate) fn row_dot(rows: &Rows, nv: usize, r: usize, v: &[f64]) -> f64 {
    rows.cols[rows.col_start[r]..rows.col_start[r + 1]].iter().map(|&i| rows.jac[r * nv + i] * v[i]).sum()
}

/// The cost at `x`, with `M (x − a₀)` into `m_dx` and `J x − aref` into `jar`.
fn cost_at(m: &NativeModel, d: &NativeData, x: &[f64], dx: &mut [f64], m_dx: &mut [f64], jar: &mut Vec<f64>) -> f64 {
    let nv = m.nv;
    for i in 0..nv {
        dx[i] = x[i] - d.qacc_smooth[i];
    }
    mass_matrix::mul(m, &d.qm, dx, m_dx);
    let mut cost = 0.5 * (0..nv).map(|i| dx[i] * m_dx[i]).sum::<f64>();
    let rows = &d.rows;
    jar.clear();
    for r in 0..rows.n {
        let y = row_dot(rows, nv, r, x) - rows.aref[r];
        jar.push(y);
        cost += row_cost(rows.kind[r], y, rows.inv_r[r], rows.r[r], rows.frictionloss[r]).0;
    }
    cost
}

/// Solves for `d.qacc`, `d.rows.force` and `d.qfrc_constraint`, and reports how the solve ended
/// (with at least one row, and `d.qm`, `d.qacc_smooth` current), starting from the cheaper of
/// `qacc_warmstart` (the last step's final acceleration, the same for all of a step's
/// Runge–Kutta stages, as in MuJoCo) and `qacc_smooth`. The minimiser is unique, so where the
/// search starts changes only how many iterations it takes.
///
/// Each iteration keeps `M (x − a₀)` and `J x − aref` up to date by adding `α M p` and `α J p`,
/// and stops when a step leaves every row in the zone it started in (a friction-loss row at its
/// bound on the same side): the step then minimised the very quadratic that holds at its end
/// point, so that point is the minimiser.
pub(crate) fn solve(m: &NativeModel, d: &mut NativeData, s: &mut NewtonScratch) -> SolveReport {
    let nv = m.nv;
    let n = d.rows.n;
    let mut x = std::mem::take(&mut d.qacc);
    s.minv_jt_ready.clear();
    s.minv_jt_ready.resize(n, false);
    s.minv_jt.resize(n * nv, 0.0);
    let mut tmp = std::mem::take(&mut d.tmp);
    // Warm start: the cheaper of the last step's acceleration and the unconstrained one.
    let cost_warm = cost_at(m, d, &d.qacc_warmstart, &mut tmp, &mut s.m_dx, &mut s.jar);
    x.copy_from_slice(&d.qacc_warmstart);
    std::mem::swap(&mut s.m_x, &mut s.m_dx);
    std::mem::swap(&mut s.jp, &mut s.jar);
    let cost_smooth = cost_at(m, d, &d.qacc_smooth, &mut tmp, &mut s.m_dx, &mut s.jar);
    // (A non-finite warm-start cost compares false and keeps the unconstrained start.)
    if cost_warm < cost_smooth {
        std::mem::swap(&mut s.m_x, &mut s.m_dx);
        std::mem::swap(&mut s.jp, &mut s.jar);
    } else {
        x.copy_from_slice(&d.qacc_smooth);
    }

    let rows = &d.rows;
    let zones = |jar: &[f64], zone: &mut Vec<Zone>| {
        zone.clear();
        zone.extend((0..n).map(|r| row_cost(rows.kind[r], jar[r], rows.inv_r[r], rows.r[r], rows.frictionloss[r]).2));
    };
    zones(&s.jar, &mut s.zone);
    let scale = 1.0 / (m.mean_inertia * nv.max(1) as f64);
    let (mut iterations, mut converged) = (0, false);
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        // Gradient M (x − a₀) + Jᵀ s'(y).
        s.grad.copy_from_slice(&s.m_dx);
        s.active.clear();
        for r in 0..n {
            let (_, slope, zone) = row_cost(rows.kind[r], s.jar[r], rows.inv_r[r], rows.r[r], rows.frictionloss[r]);
            if slope != 0.0 {
                for &i in &rows.cols[rows.col_start[r]..rows.col_start[r + 1]] {
                    s.grad[i] += rows.jac[r * nv + i] * slope;
                }
            }
            if zone == Zone::Quadratic {
                s.active.push(r);
            }
        }
        let gnorm = s.grad.iter().map(|g| g * g).sum::<f64>().sqrt();
        if !gnorm.is_finite() {
            break; // a non-finite state: not converged, and the step's check reports it
        }
        if gnorm * scale < GRADIENT_TOLERANCE {
            converged = true;
            break;
        }
        // The Newton direction p = −H⁻¹ g, H = M + Σ_quadratic D Jᵀ J.
        let solved = if s.active.len() < nv { newton_step_few_rows(m, d, s) } else { newton_step_dense(m, d, s) };
        if !solved {
            break; // cannot happen for a positive definite M; keep the current point
        }
        mass_matrix::mul(m, &d.qm, &s.search, &mut s.m_search);
        s.jp.clear();
        for r in 0..n {
            s.jp.push(row_dot(rows, nv, r, &s.search));
        }
        let alpha = line_search(m, rows, s);
        if alpha.is_nan() || alpha <= 0.0 {
            // No descent along the Newton direction: converged if the gradient is round-off.
            converged = alpha == 0.0 && gnorm * scale < NO_DESCENT_TOLERANCE;
            break;
        }
        for i in 0..nv {
            x[i] += alpha * s.search[i];
            s.m_dx[i] += alpha * s.m_search[i];
        }
        for r in 0..n {
            s.jar[r] += alpha * s.jp[r];
        }
        std::mem::swap(&mut s.zone, &mut s.previous_zone);
        zones(&s.jar, &mut s.zone);
        if s.zone == s.previous_zone {
            converged = true;
            break;
        }
    }

    // Forces at the solution (from J x − aref recomputed, not the running sum).
    d.qfrc_constraint.fill(0.0);
    let rows = &mut d.rows;
    for r in 0..n {
        let y = row_dot(rows, nv, r, &x) - rows.aref[r];
        let f = -row_cost(rows.kind[r], y, rows.inv_r[r], rows.r[r], rows.frictionloss[r]).1;
        rows.force[r] = f;
        if f != 0.0 {
            for &i in &rows.cols[rows.col_start[r]..rows.col_start[r + 1]] {
                d.qfrc_constraint[i] += rows.jac[r * nv + i] * f;
            }
        }
    }
    d.qacc = x;
    d.tmp = tmp;
    SolveReport { iterations, converged }
}

/// `s.search = −H⁻¹ g` from the dense `H = M + Σ_active Dᵣ Jᵣᵀ Jᵣ` and its Cholesky factor (when
/// at least `nv` rows are active).
fn newton_step_dense(m: &NativeModel, d: &NativeData, s: &mut NewtonScratch) -> bool {
    let nv = m.nv;
    let rows = &d.rows;
    s.hessian.fill(0.0);
    for i in 0..nv {
        s.hessian[i * nv + i] = d.qm[i * nv + i];
        for &k in m.ancestors(i) {
            s.hessian[i * nv + k] = d.qm[i * nv + k];
        }
    }
    for &r in &s.active {
        let cols = &rows.cols[rows.col_start[r]..rows.col_start[r + 1]];
        let row = &rows.jac[r * nv..(r + 1) * nv];
        let dr = rows.inv_r[r];
        for (a, &i) in cols.iter().enumerate() {
            let di = dr * row[i];
            for &k in &cols[..=a] {
                s.hessian[i * nv + k] += di * row[k];
            }
        }
    }
    if !cholesky(&mut s.hessian, nv) {
        return false;
    }
    for i in 0..nv {
        s.search[i] = -s.grad[i];
    }
    cholesky_solve(&s.hessian, nv, &mut s.search);
    true
}

/// `s.search = −H⁻¹ g` by the Woodbury identity, for fewer active rows `k` than dofs:
/// `H⁻¹ = M⁻¹ − Y (R + J Y)⁻¹ Yᵀ` with `Y = M⁻¹ Jᵀ` over the active rows, so the step costs tree
/// solves with `M`'s factor and a `k × k` Cholesky instead of an `nv × nv` one. Each row's column of
/// `Y` is computed once per solve, when the row first becomes active.
fn newton_step_few_rows(m: &NativeModel, d: &NativeData, s: &mut NewtonScratch) -> bool {
    let nv = m.nv;
    let rows = &d.rows;
    let k = s.active.len();
    for &r in &s.active {
        if !s.minv_jt_ready[r] {
            let y = &mut s.minv_jt[r * nv..(r + 1) * nv];
            y.copy_from_slice(&rows.jac[r * nv..(r + 1) * nv]);
            mass_matrix::solve(m, &d.qld, &d.qld_inv_d, y);
            s.minv_jt_ready[r] = true;
        }
    }
    // S = R + J Y over the active rows (lower triangle), factorised in the Hessian's buffer.
    for a in 0..k {
        let ra = s.active[a];
        for b in 0..=a {
            let rb = s.active[b];
            let y = &s.minv_jt[rb * nv..(rb + 1) * nv];
            let mut v = row_dot(rows, nv, ra, y);
            if a == b {
                v += rows.r[ra];
            }
            s.hessian[a * k + b] = v;
        }
    }
    if !cholesky(&mut s.hessian[..k * k], k) {
        return false;
    }
    // u = M⁻¹ g; z = S⁻¹ J u; p = −(u − Y z).
    s.search.copy_from_slice(&s.grad);
    mass_matrix::solve(m, &d.qld, &d.qld_inv_d, &mut s.search);
    s.woodbury.clear();
    for &r in &s.active {
        s.woodbury.push(row_dot(rows, nv, r, &s.search));
    }
    cholesky_solve(&s.hessian[..k * k], k, &mut s.woodbury);
    for (a, &r) in s.active.iter().enumerate() {
        let z = s.woodbury[a];
        for (p, y) in s.search.iter_mut().zip(&s.minv_jt[r * nv..(r + 1) * nv]) {
            *p -= y * z;
        }
    }
    for p in s.search.iter_mut() {
        *p = -*p;
    }
    true
}

/// The exact minimiser along `s.search` of the piecewise-quadratic cost: the root of its
/// derivative `α pᵀMp + pᵀM(x − a₀) + Σ (J p)ᵣ s'ᵣ(yᵣ + α (J p)ᵣ)`, which is piecewise linear
/// and non-decreasing in the step length.
fn line_search(m: &NativeModel, rows: &Rows, s: &mut NewtonScratch) -> f64 {
    let nv = m.nv;
    let p_m_p: f64 = (0..nv).map(|i| s.search[i] * s.m_search[i]).sum();
    let smooth_slope: f64 = (0..nv).map(|i| s.search[i] * s.m_dx[i]).sum();
    let derivative = |alpha: f64, jar: &[f64], jp: &[f64]| -> f64 {
        let mut g = alpha * p_m_p + smooth_slope;
        for r in 0..rows.n {
            if jp[r] != 0.0 {
                g += jp[r] * row_cost(rows.kind[r], jar[r] + alpha * jp[r], rows.inv_r[r], rows.r[r], rows.frictionloss[r]).1;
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
/// is not positive definite. (Row-oriented, so the inner products run over contiguous slices.)
pub(crate) fn cholesky(a: &mut [f64], n: usize) -> bool {
    for i in 0..n {
        let (done, rest) = a.split_at_mut(i * n);
        let row_i = &mut rest[..n];
        for j in 0..i {
            let row_j = &done[j * n..j * n + j + 1];
            let dot: f64 = row_i[..j].iter().zip(&row_j[..j]).map(|(x, y)| x * y).sum();
            row_i[j] = (row_i[j] - dot) / row_j[j];
        }
        let diag = row_i[i] - row_i[..i].iter().map(|x| x * x).sum::<f64>();
        if diag <= 0.0 || !diag.is_finite() {
            return false;
        }
        row_i[i] = diag.sqrt();
    }
    true
}

/// Solves `L Lᵀ x = b` in place with the factor from [`cholesky`].
pub(crate) fn cholesky_solve(l: &[f64], n: usize, x: &mut [f64]) {
    for i in 0..n {
        let row = &l[i * n..i * n + i + 1];
        let dot: f64 = row[..i].iter().zip(&x[..i]).map(|(a, b)| a * b).sum();
        x[i] = (x[i] - dot) / row[i];
    }
    for i in (0..n).rev() {
        x[i] /= l[i * n + i];
        let xi = x[i];
        let row = &l[i * n..i * n + i];
        for (xk, lik) in x[..i].iter_mut().zip(row) {
            *xk -= lik * xi;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_positive_definite_system() {
        let n = 5;
        // A = B Bᵀ + n I for a fixed B.
        let b: Vec<f64> = (0..n * n).map(|k| ((k * 37 % 11) as f64 - 5.0) / 3.0).collect();
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = (0..n).map(|k| b[i * n + k] * b[j * n + k]).sum::<f64>() + if i == j { n as f64 } else { 0.0 };
            }
        }
        let rhs: Vec<f64> = (0..n).map(|i| i as f64 - 1.5).collect();
        let mut l = a.clone();
        assert!(cholesky(&mut l, n));
        let mut x = rhs.clone();
        cholesky_solve(&l, n, &mut x);
        for i in 0..n {
            let ax: f64 = (0..n).map(|j| a[i * n + j] * x[j]).sum();
            assert!((ax - rhs[i]).abs() < 1e-12, "row {i}: {ax} vs {}", rhs[i]);
        }
        let mut indefinite = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky(&mut indefinite, 2));
    }
}
