//! MuJoCo's PGS solver, for models that ask for it (`solver="PGS"`): projected Gauss–Seidel on
//! the dual of the constraint problem, stopped as MuJoCo stops it.
//!
//! The dual (MuJoCo's computation chapter, §Dual problem): over the row forces `f`, minimise
//! `½ fᵀ AR f + fᵀ b` with `AR = J M⁻¹ Jᵀ + diag(R)` and `b = J qacc_smooth − aref`, subject to
//! `f ≥ 0` on limits, frictionless contact normals and pyramid edges, and `|f| ≤ F` on friction
//! loss (a box). Its minimiser is the primal one of `solver.rs`; PGS approaches it one row at a
//! time and, capped at `iterations` sweeps, usually stops short of it, so the answer depends on
//! the method's every convention. These follow MuJoCo 4.0.1 (its documentation for the dual, the
//! warm start and the sweep; its source, `engine_solver.c` and `engine_forward.c`, for the rest,
//! as `docs/PHYSICS.md` lists):
//! - **warm start**: the forces of `qacc_warmstart` under the primal map `f = −s'(J w − aref)`,
//!   kept if their dual cost is at most that of zero forces (0), else zero;
//! - **a sweep** visits the rows in a pseudo-random order: a permutation of the previous sweep's
//!   order by a Fisher–Yates shuffle driven by PCG32 (XSH-RR, state 0 and increment 1, one output
//!   discarded), seeded afresh at every solve; each row moves to the minimum of the dual along its
//!   own coordinate, clamped to its set, and a move that raises the cost by more than 1e-10 is
//!   undone;
//! - **momentum** (Nesterov, with O'Donoghue and Candès's gradient restart): before sweep `k`'s
//!   rows, `f ← f + β (f − f_previous)` with `β = (k − 1)/(k + 2)` counted from the last restart,
//!   projected onto the constraint set; a restart happens when the sweep's correction points
//!   against that extrapolation;
//! - **stopping**: after a sweep whose cost decrease, divided by the trace of `M`, is below
//!   `tolerance`, or after `iterations` sweeps;
//! - then `qfrc_constraint = Jᵀ f` and `qacc = qacc_smooth + M⁻¹ qfrc_constraint`.

use super::data::{NativeData, RowKind};
use super::mass_matrix;
use super::math::MIN_VAL;
use super::model::NativeModel;
use super::solver::{row_cost, row_dot, SolveReport};

/// A coordinate move that raises the dual cost by more than this is undone (MuJoCo's guard
/// against round-off and degenerate rows).
const MAX_COST_RISE: f64 = 1e-10;

/// Work space of PGS: the dual problem and the sweep's state, sized once from the model
/// (nothing in it carries from one solve to the next: the sweep order restarts every solve).
#[derive(Clone, Debug)]
pub(crate) struct PgsScratch {
    /// `D^{-1/2} L⁻ᵀ Jᵣᵀ` per row (`n × nv`), with `M = Lᵀ D L`: `AR`'s products are their dots.
    half_minv_jt: Vec<f64>,
    /// `1 / √D` of `M`'s factor.
    inv_sqrt_d: Vec<f64>,
    /// `AR = J M⁻¹ Jᵀ + diag(R)` (`n × n`, row-major, symmetric).
    ar: Vec<f64>,
    /// `b = J qacc_smooth − aref`.
    b: Vec<f64>,
    /// `1 / ARᵣᵣ`.
    inv_diag: Vec<f64>,
    /// The forces at the start of the sweep, before the momentum step, and after it.
    start: Vec<f64>,
    extrapolated: Vec<f64>,
    /// The order the rows are visited in (reshuffled every sweep).
    order: Vec<usize>,
}

impl PgsScratch {
    /// Buffers for `m`'s most rows, so that a solve never allocates.
    pub(crate) fn new(m: &NativeModel) -> Self {
        let rows = m.max_rows;
        Self {
            half_minv_jt: Vec::with_capacity(rows * m.nv),
            inv_sqrt_d: Vec::with_capacity(m.nv),
            ar: Vec::with_capacity(rows * rows),
            b: Vec::with_capacity(rows),
            inv_diag: Vec::with_capacity(rows),
            start: Vec::with_capacity(rows),
            extrapolated: Vec::with_capacity(rows),
            order: Vec::with_capacity(rows),
        }
    }
}

/// Solves for `d.rows.force`, `d.qfrc_constraint` and `d.qacc` (with the rows, `d.qm`, its
/// factor and `d.qacc_smooth` current, and at least one row), warm-started from `d.qacc_warmstart`.
pub(crate) fn solve(m: &NativeModel, d: &mut NativeData, p: &mut PgsScratch) -> SolveReport {
    let n = d.rows.n;
    build_dual(m, d, p);
    warm_start(m, d, p);
    let (iterations, converged) = sweep_until_done(m, d, p);
    // Back to joint space.
    let nv = m.nv;
    let rows = &d.rows;
    d.qfrc_constraint.fill(0.0);
    for r in 0..n {
        let f = rows.force[r];
        for &i in &rows.cols[rows.col_start[r]..rows.col_start[r + 1]] {
            d.qfrc_constraint[i] += rows.jac[r * nv + i] * f;
        }
    }
    d.qacc.copy_from_slice(&d.qfrc_constraint);
    mass_matrix::solve(m, &d.qld, &d.qld_inv_d, &mut d.qacc);
    for (a, s) in d.qacc.iter_mut().zip(&d.qacc_smooth) {
        *a += s;
    }
    SolveReport { iterations, converged }
}

/// `AR`, `b` and `1 / diag(AR)` of the current rows.
fn build_dual(m: &NativeModel, d: &NativeData, p: &mut PgsScratch) {
    let (nv, n) = (m.nv, d.rows.n);
    let rows = &d.rows;
    p.inv_sqrt_d.clear();
    p.inv_sqrt_d.extend((0..nv).map(|k| 1.0 / d.qld[k * nv + k].sqrt()));
    p.half_minv_jt.clear();
    p.half_minv_jt.extend_from_slice(&rows.jac[..n * nv]);
    for y in p.half_minv_jt.chunks_exact_mut(nv) {
        mass_matrix::half_solve(m, &d.qld, &p.inv_sqrt_d, y);
    }
    // AR = Y Yᵀ + diag(R) with Y's rows the half solves: one triangle computed and mirrored, so
    // it is exactly symmetric.
    p.ar.clear();
    p.ar.resize(n * n, 0.0);
    for r in 0..n {
        let y_r = &p.half_minv_jt[r * nv..(r + 1) * nv];
        for s in 0..=r {
            let a = dot(y_r, &p.half_minv_jt[s * nv..(s + 1) * nv]);
            p.ar[r * n + s] = a;
            p.ar[s * n + r] = a;
        }
        p.ar[r * n + r] += rows.r[r];
    }
    p.b.clear();
    p.b.extend((0..n).map(|r| row_dot(rows, nv, r, &d.qacc_smooth) - rows.aref[r]));
    p.inv_diag.clear();
    p.inv_diag.extend((0..n).map(|r| 1.0 / p.ar[r * n + r]));
}

/// `d.rows.force` from the warm start: the primal forces of `qacc_warmstart`, or zero where
/// those cost more in the dual than no force at all.
fn warm_start(m: &NativeModel, d: &mut NativeData, p: &PgsScratch) {
    let (nv, n) = (m.nv, d.rows.n);
    let rows = &mut d.rows;
    for r in 0..n {
        let y = row_dot(rows, nv, r, &d.qacc_warmstart) - rows.aref[r];
        rows.force[r] = -row_cost(rows.kind[r], y, rows.inv_r[r], rows.r[r], rows.frictionloss[r]).1;
    }
    let f = &rows.force[..n];
    let cost: f64 =
        (0..n).map(|r| f[r] * p.b[r]).sum::<f64>() + 0.5 * (0..n).map(|r| f[r] * dot(&p.ar[r * n..(r + 1) * n], f)).sum::<f64>();
    // (A non-finite cost cannot come from the finite warm start that set_state admits; it is
    // treated as a worse start, where MuJoCo's `> 0` would keep it.)
    if cost.is_nan() || cost > 0.0 {
        rows.force[..n].fill(0.0);
    }
}

/// The sweeps, from the warm-started forces: returns how many ran, and whether the last one
/// met the tolerance (rather than the iteration cap ending them).
fn sweep_until_done(m: &NativeModel, d: &mut NativeData, p: &mut PgsScratch) -> (usize, bool) {
    let (nv, n) = (m.nv, d.rows.n);
    let trace: f64 = (0..nv).map(|i| d.qm[i * nv + i]).sum();
    let scale = 1.0 / trace.max(MIN_VAL);
    let rows = &mut d.rows;
    let mut rng = Pcg32::fixed();
    p.order.clear();
    p.order.extend(0..n);
    p.start.clear();
    p.start.extend_from_slice(&rows.force[..n]);
    let mut since_restart = 0usize;
    for sweep in 0..m.iterations {
        // Nesterov's extrapolation from the last two sweeps' results.
        let beta = if sweep > 0 { (since_restart as f64 - 1.0) / (since_restart as f64 + 2.0) } else { 0.0 };
        let f = &mut rows.force[..n];
        if beta > 0.0 {
            for r in 0..n {
                let current = f[r];
                f[r] = project(rows.kind[r], rows.frictionloss[r], current + beta * (current - p.start[r]));
                p.start[r] = current;
            }
        } else {
            p.start.copy_from_slice(f);
        }
        p.extrapolated.clear();
        p.extrapolated.extend_from_slice(f);

        rng.shuffle(&mut p.order);
        let mut decrease = 0.0;
        for &r in &p.order {
            let a_row = &p.ar[r * n..(r + 1) * n];
            let residual = p.b[r] + dot(a_row, f);
            let old = f[r];
            let new = project(rows.kind[r], rows.frictionloss[r], old - residual * p.inv_diag[r]);
            let delta = new - old;
            // The dual cost's change along this coordinate (the diagonal taken as 1 / (1 / ARᵣᵣ),
            // MuJoCo's rounding of it).
            let diag = 1.0 / p.inv_diag[r];
            let change = 0.5 * delta * delta * diag + delta * residual;
            if change <= MAX_COST_RISE {
                f[r] = new;
                decrease -= change;
            }
        }

        // Restart the momentum when the sweep undid part of the extrapolation.
        let against: f64 = (0..n).map(|r| (f[r] - p.extrapolated[r]) * (p.extrapolated[r] - p.start[r])).sum();
        since_restart = if sweep > 0 && against < 0.0 { 0 } else { since_restart + 1 };
        if decrease * scale < m.tolerance {
            return (sweep + 1, true);
        }
    }
    (m.iterations, false)
}

/// `f` clamped to its row's set: the box `[−F, F]` for friction loss, `f ≥ 0` otherwise.
#[inline]
fn project(kind: RowKind, bound: f64, f: f64) -> f64 {
    match kind {
        RowKind::FrictionLoss => f.clamp(-bound, bound),
        _ => f.max(0.0),
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// O'Neill's PCG32 (XSH-RR output of a 64-bit LCG) with MuJoCo's fixed seeding: the sweep order
/// must be MuJoCo's for PGS to stop where MuJoCo's does.
struct Pcg32 {
    state: u64,
}

impl Pcg32 {
    const MULTIPLIER: u64 = 6364136223846793005;
    const INCREMENT: u64 = 1;

    /// State 0, increment 1, the first output discarded.
    fn fixed() -> Self {
        let mut rng = Self { state: 0 };
        rng.next_u32();
        rng
    }

    fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(Self::MULTIPLIER).wrapping_add(Self::INCREMENT);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        xorshifted.rotate_right((old >> 59) as u32)
    }

    /// Fisher–Yates, from the last entry down.
    fn shuffle(&mut self, v: &mut [usize]) {
        for i in (1..v.len()).rev() {
            let j = (self.next_u32() % (i as u32 + 1)) as usize;
            v.swap(i, j);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pcg32_matches_the_reference_generator() {
        // O'Neill's pcg32 with state 0 and increment 1: the state after one step is 1, so the
        // next output is that of state 1 (xorshifted = ((1 >> 18) ^ 1) >> 27 = 0).
        let mut rng = Pcg32::fixed();
        assert_eq!(rng.state, 1);
        assert_eq!(rng.next_u32(), 0);
        assert_eq!(rng.state, Pcg32::MULTIPLIER + 1);
        // A permutation, the same every time.
        let mut a: Vec<usize> = (0..35).collect();
        let mut b = a.clone();
        Pcg32::fixed().shuffle(&mut a);
        Pcg32::fixed().shuffle(&mut b);
        assert_eq!(a, b);
        let mut sorted = a.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..35).collect::<Vec<_>>());
        assert_ne!(a, sorted);
    }
}
