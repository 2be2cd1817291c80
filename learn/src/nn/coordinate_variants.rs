//! Critic evaluation on the `M·N` single-coordinate variants `{c_n, ã}_m` of a base action.
//!
//! The decomposed losses (eqs. 24, 30, 33) need `Q(s, {c_n, ã}_m)` for every state, dimension `m`
//! and bin `n`: `B·M·N` critic rows. They share almost everything. With the first layer
//! `W = [W_s W_a]`, the pre-activation of variant `(m, n)` is
//!
//! ```text
//! z₀(s, {c_n, ã}_m) = W_s s + W_a ã + b  +  W_a[:, m] (c_n − ã_m)
//! ```
//!
//! so the state part is computed once per state, each variant is that column plus a rank-one
//! correction, and only the remaining layers run over all `B·M·N` columns, in chunks that stay in cache.

use super::mlp::{copy_to_column_major, Mlp};
use crate::real::Real;
use crate::vector_isa::VectorIsa;
use faer::{MatRef, Par};

/// Reusable buffers of [`critic_on_coordinate_variants`].
#[derive(Clone, Debug, Default)]
pub struct VariantScratch<T: Real = f32> {
    input: Vec<T>,
    base_pre: Vec<T>,
    action_cols: Vec<T>,
    workers: Vec<WorkerScratch<T>>,
    /// The vector code the sweep runs; `None` for the CPU's widest.
    isa: Option<VectorIsa>,
}

/// The ping-pong activation buffers of one thread, and the sweep's.
#[derive(Clone, Debug, Default)]
struct WorkerScratch<T: Real> {
    a: Vec<T>,
    b: Vec<T>,
    u: Vec<T>,
    /// The sweep's `u` and `g` at `δ = 0`, in lane blocks (`u`'s, then `g`'s).
    cur: Vec<Lanes<T>>,
    /// A side's `δ` per step; per step its increment of `δ` and its number of events; per bin the
    /// partial sums of the last layer.
    deltas: Vec<T>,
    steps: Vec<(T, usize)>,
    dots: Vec<[T; DOT_LANES]>,
    /// The last layer's weights, and W₂'s columns, in lane blocks (column `i`'s block `p` at
    /// `i·lane_blocks + p`).
    w3: Vec<Lanes<T>>,
    w2t: Vec<Lanes<T>>,
    /// Per unit, whether it switches somewhere along a side; the units that do, ascending, their
    /// `z` and `w`, and the first step at which each is in the other state.
    flags: Vec<u8>,
    switching: Vec<usize>,
    switch_z: Vec<T>,
    switch_w: Vec<T>,
    first_step: Vec<u32>,
    /// The switching units ordered by the step at which they switch (ascending units within a
    /// step), their changes of `u` and `g` (the correction and the slope, per event), the number
    /// of events per step, and where each step's events go while they are placed.
    events: Vec<usize>,
    changes: Vec<[T; 2]>,
    step_events: Vec<usize>,
    cursor: Vec<usize>,
}

impl<T: Real> VariantScratch<T> {
    /// Empty scratch; grows on first use.
    pub fn new() -> Self {
        Self::default()
    }

    /// Scratch that runs the sweep with `isa`'s code, whatever wider code the CPU has: lets the
    /// tests check the paths that other CPUs take (`VectorIsa::Baseline` for those without AVX2).
    ///
    /// # Panics
    /// If this CPU cannot run `isa` ([`crate::vector_isa::supports`]).
    pub fn with_isa(isa: VectorIsa) -> Self {
        assert!(crate::vector_isa::supports(isa), "this CPU cannot run the {isa:?} code");
        Self { isa: Some(isa), ..Self::default() }
    }
}

/// Columns per chunk of the variant evaluation: large enough for efficient products, small
/// enough that a chunk's hidden activations stay in the L2/L3 cache.
const CHUNK_COLUMNS: usize = 2048;

/// Columns per chunk of the sweep's product: few enough that the product (`h2` values a column)
/// and W₂'s columns, which the sweep reads at random, stay in the L2 cache together.
const SWEEP_CHUNK_COLUMNS: usize = 256;

/// Writes `out[b·M·N + m·N + n] = Q(s_b, {bins[n], ã_b}_m)` for a critic on `[s; a]`.
///
/// `states` is `S × B`, `base_actions` is `M × B`, and the critic must have input `S + M` and output 1.
///
/// # Panics
/// If the shapes disagree.
#[track_caller]
pub fn critic_on_coordinate_variants<T: Real>(
    critic: &Mlp<T>,
    states: MatRef<'_, T>,
    base_actions: MatRef<'_, T>,
    bins: &[T],
    out: &mut [T],
    scratch: &mut VariantScratch<T>,
    par: Par,
) {
    let (s_dim, batch) = (states.nrows(), states.ncols());
    let (m_dim, n_bins) = (base_actions.nrows(), bins.len());
    check_shapes(critic, states, base_actions, bins, out);
    let h1 = critic.sizes()[1];
    let per_state = m_dim * n_bins;

    // State-and-base-action pre-activation, once per state.
    let in_dim = s_dim + m_dim;
    scratch.input.resize(in_dim * batch, T::zero_impl());
    for j in 0..batch {
        let col = &mut scratch.input[j * in_dim..(j + 1) * in_dim];
        for i in 0..s_dim {
            col[i] = states[(i, j)];
        }
        for i in 0..m_dim {
            col[s_dim + i] = base_actions[(i, j)];
        }
    }
    scratch.base_pre.resize(h1 * batch, T::zero_impl());
    critic.apply_layer(0, &scratch.input, batch, &mut scratch.base_pre, false, par);

    // W_a's columns, contiguous.
    scratch.action_cols.resize(h1 * m_dim, T::zero_impl());
    let w0 = critic.weight(0);
    for m in 0..m_dim {
        for o in 0..h1 {
            scratch.action_cols[m * h1 + o] = w0[(o, s_dim + m)];
        }
    }

    // The states are split into one contiguous range per thread; each runs its chunks
    // sequentially, so the threads never wait on each other inside a small product.
    let threads = match par {
        Par::Seq => 1,
        Par::Rayon(n) => n.get().min(batch),
    };
    scratch.workers.resize_with(threads, WorkerScratch::default);
    let shared = Shared {
        critic,
        base_pre: &scratch.base_pre,
        action_cols: &scratch.action_cols,
        input: &scratch.input,
        s_dim,
        m_dim,
        bins,
        isa: scratch.isa.unwrap_or_else(crate::vector_isa::widest),
    };
    if threads == 1 {
        shared.eval_states(0..batch, out, &mut scratch.workers[0]);
    } else {
        let per_thread = batch.div_ceil(threads);
        // On rayon's pool, whose threads persist between calls.
        rayon::scope(|scope| {
            let mut rest = out;
            for (t, worker) in scratch.workers.iter_mut().enumerate() {
                let range = (t * per_thread).min(batch)..((t + 1) * per_thread).min(batch);
                let (mine, tail) = rest.split_at_mut(range.len() * per_state);
                rest = tail;
                let shared = &shared;
                scope.spawn(move |_| shared.eval_states(range, mine, worker));
            }
        });
    }
}

/// What every thread of [`critic_on_coordinate_variants`] reads.
struct Shared<'a, T: Real> {
    critic: &'a Mlp<T>,
    base_pre: &'a [T],
    action_cols: &'a [T],
    input: &'a [T],
    s_dim: usize,
    m_dim: usize,
    bins: &'a [T],
    isa: VectorIsa,
}

impl<T: Real> Shared<'_, T> {
    /// Evaluates the variants of the states `range` into `out` (their `range.len()·M·N` values).
    fn eval_states(&self, range: std::ops::Range<usize>, out: &mut [T], worker: &mut WorkerScratch<T>) {
        if self.sweepable() {
            return self.sweep_states(range, out, worker);
        }
        self.dense_states(range, out, worker);
    }

    /// The sweep applies to `[in, h1, h2, 1]` ReLU critics with strictly ascending bins.
    fn sweepable(&self) -> bool {
        let c = self.critic;
        c.num_layers() == 3
            && c.hidden_activation() == super::Activation::Relu
            && c.output_activation() == super::Activation::Identity
            && self.bins.windows(2).all(|w| w[0] < w[1])
    }

    /// Piecewise-linear sweep along each dimension's bins. For fixed `(s, ã, m)` the first hidden
    /// layer is `h(δ) = relu(z + w δ)` with `δ = c_n − ã_m` ascending, and each unit changes state at
    /// most once, so the second layer's pre-activation `u(δ) = W₂ h(δ) + b₂` is updated from bin to
    /// bin as `u += Δ·g` (`g = W₂ (w ⊙ active)`) plus one correction per unit that switches: about
    /// four matrix-vector products per dimension instead of `N`. Exact up to rounding.
    ///
    /// The vector loops are compiled three times: with AVX-512, or AVX2 and FMA, where the CPU
    /// has them (chosen at run time, so the binary stays portable), and for baseline x86-64.
    fn sweep_states(&self, range: std::ops::Range<usize>, out: &mut [T], worker: &mut WorkerScratch<T>) {
        match self.isa {
            // SAFETY: `supports` (through `widest` or `with_isa`) found every feature each variant
            // is compiled with.
            #[cfg(target_arch = "x86_64")]
            VectorIsa::Avx512 => unsafe { self.sweep_states_avx512(range, out, worker) },
            #[cfg(target_arch = "x86_64")]
            VectorIsa::Avx2Fma => unsafe { self.sweep_states_avx2(range, out, worker) },
            _ => self.sweep_states_with::<false, 1>(range, out, worker),
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn sweep_states_avx2(&self, range: std::ops::Range<usize>, out: &mut [T], worker: &mut WorkerScratch<T>) {
        self.sweep_states_with::<true, 1>(range, out, worker)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    unsafe fn sweep_states_avx512(&self, range: std::ops::Range<usize>, out: &mut [T], worker: &mut WorkerScratch<T>) {
        self.sweep_states_with::<true, 2>(range, out, worker)
    }

    /// The sweep; `FUSED` selects fused multiply-adds (only where the code has hardware FMA), and
    /// a pass holds `GROUP` lane blocks in registers (two where there are 32 vector registers of
    /// 16 f32 lanes, so that each step has twice the independent chains over the fused
    /// multiply-add's latency). The partial sums take the units in the same order whatever
    /// `GROUP`, so AVX2 and AVX-512 give the same bits.
    ///
    /// Every dimension's sweep starts at the base action itself (`δ = 0`), which is the same point
    /// for all `M` dimensions of a state: `W₂ h(ã)` is one column per state, and with the `M`
    /// columns `W₂ (w_m ⊙ active(ã))` the product has `B + B·M` columns (not `2·B·M`). From there
    /// the sweep goes up through the bins above `ã_m` and down through those below.
    #[inline(always)]
    fn sweep_states_with<const FUSED: bool, const GROUP: usize>(
        &self,
        range: std::ops::Range<usize>,
        out: &mut [T],
        worker: &mut WorkerScratch<T>,
    ) {
        let c = self.critic;
        let (h1, h2) = (c.sizes()[1], c.sizes()[2]);
        let (n, m_dim) = (self.bins.len(), self.m_dim);
        let zero = T::zero_impl();
        let w2 = c.weight(1); // h2 × h1
        let w3 = c.weight(2); // 1 × h2

        // w₃ and W₂'s columns in lane blocks, zero-padded to whole passes of the sweep.
        let lane_blocks = h2.div_ceil(SWEEP_LANES).next_multiple_of(GROUP);
        let no_lanes = [[zero; DOT_LANES]; BLOCKS];
        worker.w3.clear();
        worker.w3.resize(lane_blocks, no_lanes);
        for (k, x) in worker.w3.as_flattened_mut().as_flattened_mut()[..h2].iter_mut().enumerate() {
            *x = w3[(0, k)];
        }
        worker.w2t.clear();
        worker.w2t.resize(h1 * lane_blocks, no_lanes);
        for (i, column) in worker.w2t.chunks_exact_mut(lane_blocks).enumerate() {
            for (k, x) in column.as_flattened_mut().as_flattened_mut()[..h2].iter_mut().enumerate() {
                *x = w2[(k, i)];
            }
        }
        let states_per_chunk = (SWEEP_CHUNK_COLUMNS / (1 + m_dim)).max(1);
        let mut start = range.start;
        while start < range.end {
            let end = (start + states_per_chunk).min(range.end);
            let states = end - start;
            let cols = states * (1 + m_dim);
            // h(ã) per state, then W⊙active(ã) per (state, dimension): one product for both.
            worker.a.resize(h1 * cols, zero);
            let (bases, masks) = worker.a[..h1 * cols].split_at_mut(h1 * states);
            for (jj, j) in (start..end).enumerate() {
                let z = &self.base_pre[j * h1..(j + 1) * h1];
                for (h, &zi) in bases[jj * h1..(jj + 1) * h1].iter_mut().zip(z) {
                    *h = if zi < zero { zero } else { zi };
                }
                for m in 0..m_dim {
                    let w = &self.action_cols[m * h1..(m + 1) * h1];
                    let mask = &mut masks[(jj * m_dim + m) * h1..(jj * m_dim + m + 1) * h1];
                    for ((mk, &zi), &wi) in mask.iter_mut().zip(z).zip(w) {
                        *mk = if zi > zero { wi } else { zero };
                    }
                }
            }
            worker.u.resize(h2 * cols, zero);
            {
                let src = MatRef::from_column_major_slice(&worker.a[..h1 * cols], h1, cols);
                let dst = faer::MatMut::from_column_major_slice_mut(&mut worker.u[..h2 * cols], h2, cols);
                super::gemm::matmul(dst, faer::Accum::Replace, w2, src, T::one_impl(), Par::Seq);
            }
            for (jj, j) in (start..end).enumerate() {
                for m in 0..m_dim {
                    let at = (j - range.start) * m_dim * n + m * n;
                    let columns = (jj, states + jj * m_dim + m);
                    self.sweep_pair::<FUSED, GROUP>(j, m, columns, &mut out[at..at + n], worker);
                }
            }
            start = end;
        }
    }

    /// One dimension `m` of state `j`: the values at every bin, from the product's columns
    /// `(u, g)` (`W₂ h(ã)` and `W₂ (w_m ⊙ active(ã))`), up through the bins at or above `ã_m`,
    /// then down through those below.
    #[inline(always)]
    fn sweep_pair<const FUSED: bool, const GROUP: usize>(
        &self,
        j: usize,
        m: usize,
        columns: (usize, usize),
        out: &mut [T],
        worker: &mut WorkerScratch<T>,
    ) {
        let n = self.bins.len();
        let am = self.input[j * (self.s_dim + self.m_dim) + self.s_dim + m];
        let zero = T::zero_impl();
        let above = (0..n).find(|&b| self.bins[b] - am >= zero).unwrap_or(n);
        if above < n {
            self.sweep_side::<FUSED, GROUP>(j, m, columns, am, |t| above + t, n - above, out, worker);
        }
        if above > 0 {
            self.sweep_side::<FUSED, GROUP>(j, m, columns, am, |t| above - 1 - t, above, out, worker);
        }
    }

    /// The values at the bins `bin(0), …, bin(steps − 1)` (moving away from the base action `am`
    /// on one side), from `δ = 0`. The first hidden layer along the side is `h(δ) = relu(z + w δ)`,
    /// and each unit changes state at most once (z + w·δ is monotone in δ, and so is its
    /// rounding), so the second layer's pre-activation `u(δ) = W₂ h(δ) + b₂` is updated from bin
    /// to bin as `u += Δ·g` (`g = W₂ (w ⊙ active)`) plus one correction per unit that switches.
    #[allow(clippy::too_many_arguments)] // the pair's coordinates and its side
    #[inline(always)]
    fn sweep_side<const FUSED: bool, const GROUP: usize>(
        &self,
        j: usize,
        m: usize,
        (u_col, g_col): (usize, usize),
        am: T,
        bin: impl Fn(usize) -> usize,
        steps: usize,
        out: &mut [T],
        worker: &mut WorkerScratch<T>,
    ) {
        let c = self.critic;
        let (h1, h2) = (c.sizes()[1], c.sizes()[2]);
        let z = &self.base_pre[j * h1..(j + 1) * h1];
        let w = &self.action_cols[m * h1..(m + 1) * h1];
        worker.deltas.clear();
        worker.deltas.extend((0..steps).map(|t| self.bins[bin(t)] - am));
        switch_events(z, w, worker);
        // u (with b₂) and g at δ = 0, padded with zeros to whole passes, as are W₂'s columns
        // and w₃: the padding lanes add relu(0)·0.
        let zero = T::zero_impl();
        let lane_blocks = worker.w3.len(); // a whole number of passes (GROUP blocks each)
        worker.cur.clear();
        worker.cur.resize(2 * lane_blocks, [[zero; DOT_LANES]; BLOCKS]);
        let (u0, g0) = worker.cur.split_at_mut(lane_blocks);
        let (u0, g0) = (u0.as_flattened_mut().as_flattened_mut(), g0.as_flattened_mut().as_flattened_mut());
        for ((x, &u), &b) in u0.iter_mut().zip(&worker.u[u_col * h2..(u_col + 1) * h2]).zip(c.bias(1)) {
            *x = u + b;
        }
        g0[..h2].copy_from_slice(&worker.u[g_col * h2..(g_col + 1) * h2]);
        // Per step, its increment of δ (from the previous step's δ, the first from 0) and events.
        worker.steps.clear();
        let mut previous = zero;
        for (t, &d) in worker.deltas.iter().enumerate() {
            worker.steps.push((d - previous, worker.step_events[t]));
            previous = d;
        }
        worker.dots.clear();
        worker.dots.resize(steps, [zero; DOT_LANES]);
        let side = Side { steps: &worker.steps, units: &worker.events, changes: &worker.changes, w2t: &worker.w2t, w3: &worker.w3 };
        let (u0, g0) = worker.cur.split_at(lane_blocks);
        for p in (0..lane_blocks).step_by(GROUP) {
            side.sweep_lanes::<FUSED, GROUP>(p, lane_group(u0, p), lane_group(g0, p), &mut worker.dots);
        }
        let b3 = c.bias(2)[0];
        for (t, dot) in worker.dots.iter().enumerate() {
            let mut total = zero;
            for &d in dot {
                total += d;
            }
            out[bin(t)] = b3 + total;
        }
    }

    /// The dense path: every variant's first-layer column, then the remaining layers as products.
    fn dense_states(&self, range: std::ops::Range<usize>, out: &mut [T], worker: &mut WorkerScratch<T>) {
        let critic = self.critic;
        let h1 = critic.sizes()[1];
        let in_dim = self.s_dim + self.m_dim;
        let per_state = self.m_dim * self.bins.len();
        let states_per_chunk = (CHUNK_COLUMNS / per_state).max(1);
        let hidden = critic.hidden_activation();
        let first_act = if critic.num_layers() == 1 { critic.output_activation() } else { hidden };
        let mut start = range.start;
        while start < range.end {
            let end = (start + states_per_chunk).min(range.end);
            let cols = (end - start) * per_state;
            worker.a.resize(h1 * cols, T::zero_impl());
            // Rank-one corrections of the shared pre-activation.
            let mut c = 0;
            for j in start..end {
                let base = &self.base_pre[j * h1..(j + 1) * h1];
                for m in 0..self.m_dim {
                    let wa = &self.action_cols[m * h1..(m + 1) * h1];
                    let am = self.input[j * in_dim + self.s_dim + m];
                    for &bin in self.bins {
                        let shift = bin - am;
                        let dst = &mut worker.a[c * h1..(c + 1) * h1];
                        for ((d, &z), &w) in dst.iter_mut().zip(base).zip(wa) {
                            *d = z + w * shift;
                        }
                        c += 1;
                    }
                }
            }
            first_act.apply(&mut worker.a[..h1 * cols]);
            // The remaining layers over the whole chunk.
            let mut src_is_a = true;
            for l in 1..critic.num_layers() {
                let rows = critic.sizes()[l + 1];
                let (src, dst) = if src_is_a { (&worker.a, &mut worker.b) } else { (&worker.b, &mut worker.a) };
                dst.resize(rows * cols, T::zero_impl());
                critic.apply_layer(l, &src[..critic.sizes()[l] * cols], cols, &mut dst[..rows * cols], true, Par::Seq);
                src_is_a = !src_is_a;
            }
            let result = if src_is_a { &worker.a } else { &worker.b };
            let offset = (start - range.start) * per_state;
            out[offset..offset + cols].copy_from_slice(&result[..cols]);
            start = end;
        }
    }
}

/// Lanes of the second layer's `u` and `g` in one lane block; a pass of the sweep keeps one or
/// two blocks in registers.
const SWEEP_LANES: usize = 32;

/// Partial sums per bin of the last layer's dot product, each lane a fixed residue of the unit
/// index (a fixed order, so the result is deterministic): for f32, one AVX-512 register, two
/// AVX2 ones.
const DOT_LANES: usize = 16;

/// The switching units of one side of a sweep, grouped by the step at which they switch, with
/// their corrections of `u` and `g` (`worker.deltas` holds the side's `δ` per step, `z` and `w`
/// the unit pre-activations at `δ = 0` and their slopes).
#[inline(always)]
fn switch_events<T: Real>(z: &[T], w: &[T], worker: &mut WorkerScratch<T>) {
    let zero = T::zero_impl();
    let d = &worker.deltas;
    let steps = d.len();
    // The units whose state at the side's last bin differs from theirs at δ = 0 (a branch-free
    // pass in vector registers), ascending, skipping the words of eight units without one (most).
    let last = d[steps - 1];
    worker.flags.clear();
    worker.flags.extend(z.iter().zip(w).map(|(&zi, &wi)| ((zi > zero) != (zi + wi * last > zero)) as u8));
    worker.flags.resize(z.len().next_multiple_of(8), 0);
    worker.switching.clear();
    for (word_at, word) in worker.flags.chunks_exact(8).enumerate() {
        let mut word = u64::from_le_bytes(word.try_into().expect("eight flags"));
        while word != 0 {
            let byte = word.trailing_zeros() / 8;
            worker.switching.push(word_at * 8 + byte as usize);
            word &= !(0xff << (8 * byte));
        }
    }
    let switching = worker.switching.len();
    // Per switching unit, its first step in the other state: the number of steps still in the
    // state of δ = 0, since z + w·δ is monotone along the side, and so is its rounding. A
    // branch-free count over the gathered units, with the same comparisons as a scan of every bin.
    worker.switch_z.clear();
    worker.switch_z.extend(worker.switching.iter().map(|&i| z[i]));
    worker.switch_w.clear();
    worker.switch_w.extend(worker.switching.iter().map(|&i| w[i]));
    worker.first_step.clear();
    worker.first_step.resize(switching, 0);
    for &dt in d {
        for ((f, &zi), &wi) in worker.first_step.iter_mut().zip(&worker.switch_z).zip(&worker.switch_w) {
            *f += ((zi + wi * dt > zero) == (zi > zero)) as u32;
        }
    }
    // Grouped by step (a counting sort, units ascending inside a step).
    worker.step_events.clear();
    worker.step_events.resize(steps, 0);
    for &f in &worker.first_step {
        worker.step_events[f as usize] += 1;
    }
    // `cursor[t]`: where step `t`'s events start.
    worker.cursor.clear();
    let mut at = 0;
    for &count in &worker.step_events {
        worker.cursor.push(at);
        at += count;
    }
    // Each placed with the change it makes: `u` gains `h_after − h_before` minus the slope term
    // already added for a unit that was active, and `g` loses or gains the unit's slope.
    worker.events.resize(switching, 0);
    worker.changes.resize(switching, [zero; 2]);
    for ((&i, &f), (&zi, &wi)) in worker.switching.iter().zip(&worker.first_step).zip(worker.switch_z.iter().zip(&worker.switch_w)) {
        let t = f as usize;
        let before_d = if t == 0 { zero } else { d[t - 1] };
        let before = zi + wi * before_d;
        let after = zi + wi * d[t];
        let was_on = before > zero;
        let h_before = if before < zero { zero } else { before };
        let h_after = if after < zero { zero } else { after };
        let correction = h_after - h_before - if was_on { wi * (d[t] - before_d) } else { zero };
        let e = &mut worker.cursor[t];
        worker.events[*e] = i;
        worker.changes[*e] = [correction, if was_on { -wi } else { wi }];
        *e += 1;
    }
}

/// Blocks of [`DOT_LANES`] lanes in a lane block.
const BLOCKS: usize = SWEEP_LANES / DOT_LANES;

/// [`SWEEP_LANES`] lanes of a vector, as the sweep's registers hold them.
type Lanes<T> = [[T; DOT_LANES]; BLOCKS];

/// The lane blocks `p..p + GROUP` of `v`, copied (for registers).
#[inline(always)]
fn lane_group<T: Real, const GROUP: usize>(v: &[Lanes<T>], p: usize) -> [Lanes<T>; GROUP] {
    v[p..p + GROUP].try_into().expect("a group of lane blocks")
}

/// What one side of a sweep reads while it walks its bins.
struct Side<'a, T: Real> {
    steps: &'a [(T, usize)],
    units: &'a [usize],
    changes: &'a [[T; 2]],
    w2t: &'a [Lanes<T>],
    w3: &'a [Lanes<T>],
}

impl<T: Real> Side<'_, T> {
    /// The lane blocks `p..p + GROUP` of `u` and `g` through every step, held in registers; adds
    /// each step's `relu(u)·w₃` over those lanes to its partial sums.
    #[inline(always)]
    fn sweep_lanes<const FUSED: bool, const GROUP: usize>(
        &self,
        p: usize,
        mut u: [Lanes<T>; GROUP],
        mut g: [Lanes<T>; GROUP],
        dots: &mut [[T; DOT_LANES]],
    ) {
        let mul_add = |a: T, b: T, c: T| if FUSED { a.fused_mul_add(b, c) } else { a * b + c };
        let zero = T::zero_impl();
        let lane_blocks = self.w3.len();
        let w3: [Lanes<T>; GROUP] = lane_group(self.w3, p);
        let mut events = self.units.iter().zip(self.changes);
        for (&(step, count), dot) in self.steps.iter().zip(dots) {
            for b in 0..GROUP {
                for k in 0..BLOCKS {
                    for q in 0..DOT_LANES {
                        u[b][k][q] = mul_add(step, g[b][k][q], u[b][k][q]);
                    }
                }
            }
            for (&unit, &[correction, sign]) in events.by_ref().take(count) {
                let col = &self.w2t[unit * lane_blocks + p..][..GROUP];
                for b in 0..GROUP {
                    for k in 0..BLOCKS {
                        for q in 0..DOT_LANES {
                            u[b][k][q] = mul_add(col[b][k][q], correction, u[b][k][q]);
                            g[b][k][q] = mul_add(col[b][k][q], sign, g[b][k][q]);
                        }
                    }
                }
            }
            let mut sum = *dot;
            for b in 0..GROUP {
                for k in 0..BLOCKS {
                    for q in 0..DOT_LANES {
                        let h = if u[b][k][q] < zero { zero } else { u[b][k][q] };
                        sum[q] = mul_add(h, w3[b][k][q], sum[q]);
                    }
                }
            }
            *dot = sum;
        }
    }
}

/// The same values as [`critic_on_coordinate_variants`], by materialising all `B·M·N` joint
/// actions and running the critic on them: the reference for tests and benchmarks.
///
/// # Panics
/// If the shapes disagree.
#[track_caller]
#[allow(clippy::too_many_arguments)] // the fast path's arguments, so benchmarks and tests swap one for the other
pub fn critic_on_coordinate_variants_plain<T: Real>(
    critic: &Mlp<T>,
    states: MatRef<'_, T>,
    base_actions: MatRef<'_, T>,
    bins: &[T],
    out: &mut [T],
    cache: &mut super::InferScratch<T>,
    inputs: &mut Vec<T>,
    par: Par,
) {
    check_shapes(critic, states, base_actions, bins, out);
    let (s_dim, batch) = (states.nrows(), states.ncols());
    let (m_dim, n_bins) = (base_actions.nrows(), bins.len());
    let in_dim = s_dim + m_dim;
    let rows = batch * m_dim * n_bins;
    inputs.resize(in_dim * rows, T::zero_impl());
    let mut state_col = vec![T::zero_impl(); s_dim];
    let mut action_col = vec![T::zero_impl(); m_dim];
    let mut c = 0;
    for j in 0..batch {
        copy_to_column_major(states.subcols(j, 1), &mut state_col);
        copy_to_column_major(base_actions.subcols(j, 1), &mut action_col);
        for m in 0..m_dim {
            for &bin in bins {
                let col = &mut inputs[c * in_dim..(c + 1) * in_dim];
                col[..s_dim].copy_from_slice(&state_col);
                col[s_dim..].copy_from_slice(&action_col);
                col[s_dim + m] = bin;
                c += 1;
            }
        }
    }
    let q = critic.infer(MatRef::from_column_major_slice(inputs, in_dim, rows), cache, par);
    for (o, k) in out.iter_mut().zip(0..rows) {
        *o = q[(0, k)];
    }
}

#[track_caller]
fn check_shapes<T: Real>(critic: &Mlp<T>, states: MatRef<'_, T>, base_actions: MatRef<'_, T>, bins: &[T], out: &[T]) {
    assert_eq!(states.ncols(), base_actions.ncols(), "states and base actions have different batch sizes");
    assert_eq!(
        critic.input_dim(),
        states.nrows() + base_actions.nrows(),
        "critic input is {}, expected state {} + action {}",
        critic.input_dim(),
        states.nrows(),
        base_actions.nrows()
    );
    assert_eq!(critic.output_dim(), 1, "a critic has one output");
    assert_eq!(out.len(), states.ncols() * base_actions.nrows() * bins.len(), "output buffer is not B·M·N long");
}
