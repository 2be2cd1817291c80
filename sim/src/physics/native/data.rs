//! The native backend's mutable state: MuJoCo's `mjData` fields for these models, every buffer
//! sized once from the model so that a step never allocates. (The constraint solvers keep their
//! own work space, `solver.rs` and `pgs.rs`: nothing in it outlives a solve.)

use super::math::{Quat, IDENTITY, M3, V3, V6};
use super::model::NativeModel;

/// One contact between two geoms (MuJoCo's `mjContact`).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Contact {
    /// The two geoms (`geom[0]` of the lower type): the force acts from `geom[0]` onto `geom[1]`.
    pub geom: [usize; 2],
    /// Index of the geom pair in `NativeModel::pairs` (its contact parameters).
    pub pair: usize,
    /// Signed distance (negative: penetration).
    pub dist: f64,
    /// Midpoint between the two surfaces.
    pub pos: V3,
    /// Rows: the normal (from geom 0 to geom 1), then the two tangents.
    pub frame: M3,
    /// First constraint row, when the contact is active (`dist < margin`).
    pub efc_address: Option<usize>,
}

/// What a constraint row constrains.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum RowKind {
    /// Dry friction of a dof (a Huber cost, `|f| ≤ frictionloss`).
    FrictionLoss,
    /// One side of a joint's range (`f ≥ 0`).
    Limit,
    /// The normal of a condim-1 contact (`f ≥ 0`).
    ContactFrictionless,
    /// One edge of a pyramidal friction cone (`f ≥ 0`).
    ContactPyramidal,
}

/// The constraint rows of the current state (MuJoCo's `efc_*` arrays).
#[derive(Clone, Debug, Default)]
pub(crate) struct Rows {
    pub n: usize,
    pub kind: Vec<RowKind>,
    /// The object: dof (friction loss), joint (limit) or contact index.
    pub id: Vec<usize>,
    /// Jacobian rows, `n × nv` row-major.
    pub jac: Vec<f64>,
    /// The columns a row can be non-zero in, ascending: row `r`'s are
    /// `cols[col_start[r]..col_start[r + 1]]`.
    pub cols: Vec<usize>,
    pub col_start: Vec<usize>,
    pub pos: Vec<f64>,
    pub margin: Vec<f64>,
    /// Friction-loss bound (friction-loss rows only).
    pub frictionloss: Vec<f64>,
    /// Impedance `d(r)`, regularisation `R` and its inverse `D = 1/R` (MuJoCo's `efc_D`),
    /// reference acceleration.
    pub imp: Vec<f64>,
    pub r: Vec<f64>,
    pub inv_r: Vec<f64>,
    pub aref: Vec<f64>,
    /// `J·qvel`.
    pub vel: Vec<f64>,
    /// The solved constraint force.
    pub force: Vec<f64>,
}

/// State saved across the stages of Runge–Kutta.
#[derive(Clone, Debug, Default)]
pub(crate) struct RungeKuttaScratch {
    pub qpos0: Vec<f64>,
    pub qvel0: Vec<f64>,
    /// Per stage: the position rate `k` (qvel layout) and the acceleration.
    pub rate: [Vec<f64>; 4],
    pub acc: [Vec<f64>; 4],
    pub combined: Vec<f64>,
}

/// The native backend's data.
#[derive(Clone, Debug)]
pub(crate) struct NativeData {
    pub qpos: Vec<f64>,
    pub qvel: Vec<f64>,
    pub ctrl: Vec<f64>,
    pub qacc: Vec<f64>,
    pub qacc_smooth: Vec<f64>,
    pub qacc_warmstart: Vec<f64>,
    /// The `qpos` and `qvel` of the last forward pass: the state the derived quantities describe.
    pub qpos_forward: Vec<f64>,
    pub qvel_forward: Vec<f64>,

    pub xpos: Vec<V3>,
    pub xquat: Vec<Quat>,
    pub xmat: Vec<M3>,
    pub xipos: Vec<V3>,
    pub ximat: Vec<M3>,
    pub xanchor: Vec<V3>,
    pub xaxis: Vec<V3>,
    pub geom_xpos: Vec<V3>,
    pub geom_xmat: Vec<M3>,
    pub site_xpos: Vec<V3>,

    pub subtree_com: Vec<V3>,
    pub cinert: Vec<[f64; 10]>,
    pub crb: Vec<[f64; 10]>,
    pub cdof: Vec<V6>,
    pub cdof_dot: Vec<V6>,
    pub cvel: Vec<V6>,
    /// Bias accelerations and forces of the recursive Newton–Euler pass.
    pub cacc: Vec<V6>,
    pub cfrc: Vec<V6>,
    pub cfrc_ext: Vec<V6>,

    /// Mass matrix (dense, `nv × nv`, lower triangle and diagonal), and its tree LDLᵀ factor.
    pub qm: Vec<f64>,
    pub qld: Vec<f64>,
    /// `1 / D` of `qld` (MuJoCo's `qLDiagInv`).
    pub qld_inv_d: Vec<f64>,
    /// The factor of `M + h·diag(damping)` for Euler's implicit damping, and its `1 / D`.
    pub qld_damped: Vec<f64>,
    pub qld_damped_inv_d: Vec<f64>,

    pub qfrc_bias: Vec<f64>,
    pub qfrc_passive: Vec<f64>,
    pub qfrc_actuator: Vec<f64>,
    pub qfrc_smooth: Vec<f64>,
    pub qfrc_constraint: Vec<f64>,

    pub contacts: Vec<Contact>,
    pub rows: Rows,
    pub rk: RungeKuttaScratch,
    /// Scratch of length nv.
    pub tmp: Vec<f64>,
    /// Two point Jacobians (`2 × 3 × nv`).
    pub jac_points: Vec<f64>,
    /// Per dof, a mark for collecting a contact row's columns, and the columns collected.
    pub dof_mark: Vec<bool>,
    pub contact_cols: Vec<usize>,
}

impl NativeData {
    /// Zeroed data for `m` at `qpos0`, every buffer at its largest size.
    pub(crate) fn new(m: &NativeModel) -> Self {
        let (nv, nb, rows) = (m.nv, m.nbody, m.max_rows);
        let njnt = m.jnt_type.len();
        let ngeom = m.geom_type.len();
        let max_contacts: usize = m.pairs.iter().map(|p| NativeModel::max_contacts(p.collider)).sum();
        let zeros = |n: usize| vec![0.0; n];
        Self {
            qpos: m.qpos0.clone(),
            qvel: zeros(nv),
            ctrl: zeros(m.nu),
            qacc: zeros(nv),
            qacc_smooth: zeros(nv),
            qacc_warmstart: zeros(nv),
            qpos_forward: m.qpos0.clone(),
            qvel_forward: zeros(nv),
            xpos: vec![[0.0; 3]; nb],
            xquat: vec![[1.0, 0.0, 0.0, 0.0]; nb],
            xmat: vec![IDENTITY; nb],
            xipos: vec![[0.0; 3]; nb],
            ximat: vec![IDENTITY; nb],
            xanchor: vec![[0.0; 3]; njnt],
            xaxis: vec![[0.0; 3]; njnt],
            geom_xpos: vec![[0.0; 3]; ngeom],
            geom_xmat: vec![IDENTITY; ngeom],
            site_xpos: vec![[0.0; 3]; m.site_body.len()],
            subtree_com: vec![[0.0; 3]; nb],
            cinert: vec![[0.0; 10]; nb],
            crb: vec![[0.0; 10]; nb],
            cdof: vec![[0.0; 6]; nv],
            cdof_dot: vec![[0.0; 6]; nv],
            cvel: vec![[0.0; 6]; nb],
            cacc: vec![[0.0; 6]; nb],
            cfrc: vec![[0.0; 6]; nb],
            cfrc_ext: vec![[0.0; 6]; nb],
            qm: zeros(nv * nv),
            qld: zeros(nv * nv),
            qld_inv_d: zeros(nv),
            qld_damped: zeros(nv * nv),
            qld_damped_inv_d: zeros(nv),
            qfrc_bias: zeros(nv),
            qfrc_passive: zeros(nv),
            qfrc_actuator: zeros(nv),
            qfrc_smooth: zeros(nv),
            qfrc_constraint: zeros(nv),
            contacts: Vec::with_capacity(max_contacts),
            rows: Rows {
                n: 0,
                kind: Vec::with_capacity(rows),
                id: Vec::with_capacity(rows),
                jac: Vec::with_capacity(rows * nv),
                cols: Vec::with_capacity(rows * nv),
                col_start: Vec::with_capacity(rows + 1),
                pos: Vec::with_capacity(rows),
                margin: Vec::with_capacity(rows),
                frictionloss: Vec::with_capacity(rows),
                imp: Vec::with_capacity(rows),
                r: Vec::with_capacity(rows),
                inv_r: Vec::with_capacity(rows),
                aref: Vec::with_capacity(rows),
                vel: Vec::with_capacity(rows),
                force: Vec::with_capacity(rows),
            },
            rk: RungeKuttaScratch {
                qpos0: zeros(m.nq),
                qvel0: zeros(nv),
                rate: std::array::from_fn(|_| zeros(nv)),
                acc: std::array::from_fn(|_| zeros(nv)),
                combined: zeros(nv),
            },
            tmp: zeros(nv),
            jac_points: zeros(6 * nv),
            dof_mark: vec![false; nv],
            contact_cols: Vec::with_capacity(nv),
        }
    }
}
