//! The native backend: MuJoCo's own formulation in `f64`, written from its documentation.
//!
//! One physics step is MuJoCo's `mj_step` for these models:
//! 1. position: kinematics (`kinematics.rs`), centre-of-mass quantities, the mass matrix and its
//!    factor (`mass_matrix.rs`), collision (`collision.rs`) and the constraint rows
//!    (`constraint.rs`);
//! 2. velocity: body velocities, passive forces and the bias `c(q, v)` (`dynamics.rs`);
//! 3. actuation, `qacc_smooth = M⁻¹ (qfrc_passive − qfrc_bias + qfrc_actuator)`;
//! 4. the convex constraint problem, giving `qacc` and the constraint forces: Newton driven to
//!    the minimiser (`solver.rs`), or MuJoCo's PGS (`pgs.rs`) for models that ask for it;
//! 5. the integrator (`integrator.rs`): Euler with implicit damping, or RK4 with a full pass per
//!    stage.
//!
//! The model constants come from `model.rs`, then `invweight.rs` adds the `invweight0` constants
//! computed from that model at `qpos0`; the state lives in `data.rs` and the solvers' work space
//! with the solvers, all sized once, so stepping never allocates. `docs/PHYSICS.md` describes
//! each stage.

mod collision;
mod constraint;
/// The impedance curve, which the Rapier backend's limits use too.
pub(crate) use constraint::impedance;
mod data;
mod dynamics;
mod integrator;
mod invweight;
mod kinematics;
mod mass_matrix;
mod math;
mod model;
mod pgs;
mod solver;

use crate::error::{Error, Result};
use crate::model::{GeomType, Integrator, Model, Solver};
use data::NativeData;
use kinematics::Frame;
use math::quat_to_mat;
use model::NativeModel;
use solver::SolveReport;

/// MuJoCo's bound for a sane state value (`mjMAXVAL`): beyond it the simulation has diverged.
const MAX_VALUE: f64 = 1e10;

/// A contact of the current state, for tests and diagnostics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactInfo {
    /// The geoms (indices into the companion's geom list); the normal points from the first.
    pub geom: [usize; 2],
    /// Signed distance between the surfaces (m).
    pub dist: f64,
    /// The midpoint between the surfaces.
    pub pos: [f64; 3],
    /// Rows: normal, first tangent, second tangent.
    pub frame: [f64; 9],
    /// The distance below which the contact acts (the sum of the geoms' margins).
    pub includemargin: f64,
    /// Contact dimensionality (1: frictionless, 3: sliding friction).
    pub dim: usize,
}

/// One constraint row of the current state, as MuJoCo's `efc_*` arrays hold it, for tests and
/// diagnostics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowInfo<'a> {
    /// `"frictionloss"`, `"limit"` or `"contact"` (a normal or a pyramid edge).
    pub kind: &'static str,
    /// The Jacobian row (`nv` entries; `efc_J`).
    pub jac: &'a [f64],
    /// The constraint's position (`efc_pos`: a contact's distance, a limit's distance to its bound).
    pub pos: f64,
    /// Regularisation (`efc_R`).
    pub r: f64,
    /// Reference acceleration (`efc_aref`).
    pub aref: f64,
    /// The solved force (`efc_force`).
    pub force: f64,
}

/// Counts of constraint rows by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RowCounts {
    /// Dof friction-loss rows.
    pub frictionloss: usize,
    /// Of those, the ones whose force sits at its bound (`|f| = frictionloss`: the dof slips).
    pub frictionloss_at_bound: usize,
    /// Joint-limit rows.
    pub limit: usize,
    /// Contact rows (normals and pyramid edges).
    pub contact: usize,
}

/// A model simulated by MuJoCo's formulation.
#[derive(Clone, Debug)]
pub struct NativeWorld {
    m: NativeModel,
    d: NativeData,
    solvers: Solvers,
}

/// The constraint solvers' work space, and what they did: the last solve's report, and counts
/// since the last `set_state`. Nothing here carries from one solve to the next, so the state a
/// step depends on is `NativeData`'s alone.
#[derive(Clone, Debug)]
struct Solvers {
    newton: solver::NewtonScratch,
    pgs: pgs::PgsScratch,
    last: SolveReport,
    solves: usize,
    total_iterations: usize,
    unconverged: usize,
}

impl Solvers {
    fn new(m: &NativeModel) -> Self {
        Self {
            newton: solver::NewtonScratch::new(m),
            pgs: pgs::PgsScratch::new(m),
            last: SolveReport { iterations: 0, converged: true },
            solves: 0,
            total_iterations: 0,
            unconverged: 0,
        }
    }

    /// `d.qacc`, the row forces and `qfrc_constraint` from the current rows, by the model's
    /// solver.
    fn solve(&mut self, m: &NativeModel, d: &mut NativeData) {
        let report = if d.rows.n == 0 {
            // Nothing constrains the motion: both solvers' answer is the unconstrained one.
            d.qacc.copy_from_slice(&d.qacc_smooth);
            d.qfrc_constraint.fill(0.0);
            SolveReport { iterations: 0, converged: true }
        } else {
            match m.solver {
                Solver::PGS => pgs::solve(m, d, &mut self.pgs),
                Solver::Newton | Solver::CG => solver::solve(m, d, &mut self.newton),
            }
        };
        self.last = report;
        self.solves += 1;
        self.total_iterations += report.iterations;
        self.unconverged += usize::from(!report.converged);
    }
}

impl NativeWorld {
    /// Compiles `model`; a feature the backend does not implement is an error naming it.
    pub fn new(model: &Model) -> Result<Self> {
        let mut m = NativeModel::new(model)?;
        invweight::set_invweight0(&mut m)?;
        let mut d = NativeData::new(&m);
        let mut solvers = Solvers::new(&m);
        forward(&m, &mut d, &mut solvers);
        Ok(Self { m, d, solvers })
    }

    /// Sets `qpos` and `qvel` exactly as given (an unnormalised quaternion stays so until the
    /// next step, as in MuJoCo) and the solver's warm start `qacc_warmstart` (zero, as in fresh
    /// MuJoCo data, when `None`), clears the contact forces, and runs one forward pass so that
    /// the derived quantities describe the new state. The pass leaves the warm start as it is
    /// (MuJoCo's `mj_forward` does too; a step sets it at its end), so the next step depends on
    /// the state, the warm start and the controls alone.
    ///
    /// # Panics
    /// If a slice's length is not `nq`, `nv` or `nv` (the `World` checks lengths and finiteness).
    #[track_caller]
    pub fn set_state(&mut self, qpos: &[f64], qvel: &[f64], qacc_warmstart: Option<&[f64]>) {
        self.d.qpos.copy_from_slice(qpos);
        self.d.qvel.copy_from_slice(qvel);
        match qacc_warmstart {
            Some(w) => self.d.qacc_warmstart.copy_from_slice(w),
            None => self.d.qacc_warmstart.fill(0.0),
        }
        forward(&self.m, &mut self.d, &mut self.solvers);
        (self.solvers.solves, self.solvers.total_iterations, self.solvers.unconverged) = (0, 0, 0);
        for w in self.d.cfrc_ext.iter_mut() {
            *w = [0.0; 6];
        }
    }

    /// Sets the controls (unclipped; the actuators clamp them to their ranges) and the actuator
    /// force they give (MuJoCo would leave `qfrc_actuator` stale until the next forward pass).
    pub fn set_ctrl(&mut self, ctrl: &[f64]) {
        self.d.ctrl.copy_from_slice(ctrl);
        dynamics::actuation(&self.m, &mut self.d);
    }

    /// One physics step (`mj_step`, then `mj_rnePostConstraint`'s contact forces). A state that
    /// leaves MuJoCo's sane range (non-finite, or beyond 1e10) is an error naming the entry.
    pub fn step(&mut self) -> Result<()> {
        let (m, d, solvers) = (&self.m, &mut self.d, &mut self.solvers);
        forward(m, d, solvers);
        match m.integrator {
            Integrator::Euler => integrator::euler(m, d),
            _ => integrator::runge_kutta(m, d, |m, d| forward(m, d, solvers)),
        }
        // The next step's warm start: the last forward pass's acceleration (the fourth stage's
        // under RK4), saved once per step as MuJoCo 4 does, so every stage of a step starts from
        // the same point.
        d.qacc_warmstart.copy_from_slice(&d.qacc);
        dynamics::contact_wrenches(m, d);
        self.check()
    }

    fn check(&self) -> Result<()> {
        for (what, v) in [("qpos", &self.d.qpos), ("qvel", &self.d.qvel), ("qacc", &self.d.qacc)] {
            if let Some(i) = v.iter().position(|x| x.is_nan() || x.abs() > MAX_VALUE) {
                return Err(Error::Diverged(format!("{}: {what}[{i}] = {} after a step (beyond MuJoCo's bound 1e10)", self.m.name, v[i])));
            }
        }
        Ok(())
    }

    /// `qpos`.
    pub fn qpos(&self) -> &[f64] {
        &self.d.qpos
    }
    /// `qvel`.
    pub fn qvel(&self) -> &[f64] {
        &self.d.qvel
    }
    /// The `qpos` and `qvel` the derived quantities describe (the last forward pass's: after an
    /// RK4 step the fourth stage's, after Euler the start of the step), as MuJoCo leaves them.
    pub fn forward_state(&self) -> (&[f64], &[f64]) {
        (&self.d.qpos_forward, &self.d.qvel_forward)
    }
    /// `qacc` of the last forward pass.
    pub fn qacc(&self) -> &[f64] {
        &self.d.qacc
    }
    /// `qacc_warmstart`: where the next step's constraint solves start (the last step's final
    /// `qacc`, or what `set_state` was given). Part of the state for PGS, which stops short of
    /// the minimiser; Newton reaches the same minimiser from any start.
    pub fn qacc_warmstart(&self) -> &[f64] {
        &self.d.qacc_warmstart
    }
    /// The controls.
    pub fn ctrl(&self) -> &[f64] {
        &self.d.ctrl
    }
    /// Body frame origins (entry 0: the world).
    pub fn xpos(&self) -> &[[f64; 3]] {
        &self.d.xpos
    }
    /// Body orientations (w, x, y, z).
    pub fn xquat(&self) -> &[[f64; 4]] {
        &self.d.xquat
    }
    /// Body centres of mass.
    pub fn xipos(&self) -> &[[f64; 3]] {
        &self.d.xipos
    }
    /// Centre of mass of each body's subtree.
    pub fn subtree_com(&self) -> &[[f64; 3]] {
        &self.d.subtree_com
    }
    /// `cinert` (inertia about the tree's reference point, world axes).
    pub fn cinert(&self) -> &[[f64; 10]] {
        &self.d.cinert
    }
    /// `cvel` (`[ω; v]` at the reference point).
    pub fn cvel(&self) -> &[[f64; 6]] {
        &self.d.cvel
    }
    /// `cfrc_ext` (`[torque; force]` of the contacts at the reference point; zero after `set_state`).
    pub fn cfrc_ext(&self) -> &[[f64; 6]] {
        &self.d.cfrc_ext
    }
    /// `qfrc_actuator`.
    pub fn qfrc_actuator(&self) -> &[f64] {
        &self.d.qfrc_actuator
    }
    /// `qfrc_bias` = c(q, v).
    pub fn qfrc_bias(&self) -> &[f64] {
        &self.d.qfrc_bias
    }
    /// `qfrc_constraint` = Jᵀ f.
    pub fn qfrc_constraint(&self) -> &[f64] {
        &self.d.qfrc_constraint
    }
    /// Site positions.
    pub fn site_xpos(&self) -> &[[f64; 3]] {
        &self.d.site_xpos
    }
    /// `body_invweight0` ([translation, rotation] per body, entry 0 the world).
    pub fn body_invweight0(&self) -> &[[f64; 2]] {
        &self.m.body_invweight0
    }
    /// `dof_invweight0`.
    pub fn dof_invweight0(&self) -> &[f64] {
        &self.m.dof_invweight0
    }

    /// Iterations of the last constraint solve (Newton steps, or PGS sweeps), and whether it
    /// converged: Newton reached the minimiser, or PGS met its tolerance before its iteration cap.
    pub fn last_solve(&self) -> (usize, bool) {
        (self.solvers.last.iterations, self.solvers.last.converged)
    }

    /// The constraint solves since the last `set_state` (its own forward pass excluded) that did
    /// not converge (as [`Self::last_solve`] counts it); every stage of every step solves once.
    pub fn unconverged_solves(&self) -> usize {
        self.solvers.unconverged
    }

    /// The constraint solves since the last `set_state` (its own forward pass excluded) and their
    /// iterations summed (Newton steps, or PGS sweeps).
    pub fn solver_work(&self) -> (usize, usize) {
        (self.solvers.solves, self.solvers.total_iterations)
    }

    /// The contacts of the last forward pass.
    pub fn contacts(&self) -> impl Iterator<Item = ContactInfo> + '_ {
        self.d.contacts.iter().map(|c| {
            let pair = &self.m.pairs[c.pair];
            ContactInfo { geom: c.geom, dist: c.dist, pos: c.pos, frame: c.frame, includemargin: pair.margin, dim: pair.condim }
        })
    }

    /// The constraint rows of the last forward pass, in MuJoCo's order.
    pub fn rows(&self) -> impl Iterator<Item = RowInfo<'_>> + '_ {
        let (rows, nv) = (&self.d.rows, self.m.nv);
        (0..rows.n).map(move |r| RowInfo {
            kind: match rows.kind[r] {
                data::RowKind::FrictionLoss => "frictionloss",
                data::RowKind::Limit => "limit",
                data::RowKind::ContactFrictionless | data::RowKind::ContactPyramidal => "contact",
            },
            jac: &rows.jac[r * nv..(r + 1) * nv],
            pos: rows.pos[r],
            r: rows.r[r],
            aref: rows.aref[r],
            force: rows.force[r],
        })
    }

    /// The constraint rows of the last forward pass, by kind.
    pub fn row_counts(&self) -> RowCounts {
        let mut c = RowCounts::default();
        let rows = &self.d.rows;
        for (r, k) in rows.kind[..rows.n].iter().enumerate() {
            match k {
                data::RowKind::FrictionLoss => {
                    c.frictionloss += 1;
                    c.frictionloss_at_bound += usize::from(rows.force[r].abs() == rows.frictionloss[r]);
                }
                data::RowKind::Limit => c.limit += 1,
                _ => c.contact += 1,
            }
        }
        c
    }

    /// The lowest point (z, m) of the geoms that can touch a plane, at the current `qpos` (whose
    /// frames the last forward pass need not have: the body frames are recomputed here).
    pub fn lowest_geom_point(&self) -> f64 {
        let m = &self.m;
        let mut frames = vec![Frame::WORLD; m.nbody];
        for b in 1..m.nbody {
            let parent = &frames[m.body_parent[b]];
            let (pos, quat) = kinematics::body_frame(m, &self.d.qpos, b, (parent.pos, parent.quat, &parent.mat), |_, _, _| {});
            frames[b] = Frame { pos, quat, mat: quat_to_mat(quat) };
        }
        let mut low = f64::INFINITY;
        for g in (0..m.geom_type.len()).filter(|&g| m.geom_touches_plane[g]) {
            let body = &frames[m.geom_body[g]];
            let (c, r) = (kinematics::geom_centre(m, g, body.pos, &body.mat), kinematics::geom_rotation(m, g, body.quat, &body.mat));
            let size = m.geom_size[g];
            let z = match m.geom_type[g] {
                GeomType::Capsule => c[2] - r[8].abs() * size[1] - size[0],
                _ => c[2] - size[0],
            };
            low = low.min(z);
        }
        low
    }
}

/// MuJoCo's `mj_forward` for these models: everything from `qpos`, `qvel` and `ctrl` to `qacc`.
fn forward(m: &NativeModel, d: &mut NativeData, solvers: &mut Solvers) {
    d.qpos_forward.copy_from_slice(&d.qpos);
    d.qvel_forward.copy_from_slice(&d.qvel);
    kinematics::kinematics(m, d);
    kinematics::com_pos(m, d);
    mass_matrix::composite_rigid_body(m, d);
    d.qld.copy_from_slice(&d.qm);
    mass_matrix::factor(m, &mut d.qld, &mut d.qld_inv_d);
    collision::collide(m, d);
    constraint::make_rows(m, d);
    dynamics::com_vel(m, d);
    dynamics::passive(m, d);
    dynamics::bias(m, d);
    dynamics::actuation(m, d);
    for i in 0..m.nv {
        d.qfrc_smooth[i] = d.qfrc_passive[i] - d.qfrc_bias[i] + d.qfrc_actuator[i];
    }
    d.qacc_smooth.copy_from_slice(&d.qfrc_smooth);
    mass_matrix::solve(m, &d.qld, &d.qld_inv_d, &mut d.qacc_smooth);
    solvers.solve(m, d);
}
