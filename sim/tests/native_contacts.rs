//! Native backend, contacts: at every recorded state of
//! `tests/golden/<task>.json` that is not grazing (no contact, MuJoCo's or ours, within 1e-9 m of
//! the distance where it starts to act), the contacts equal MuJoCo's: the same count, and per geom
//! pair the same distances, positions and frames to 1e-12 (measured: 4e-15 at worst); the
//! constraint rows are MuJoCo's, row by row in its order: the same kinds, and the Jacobian,
//! `efc_pos`, `efc_R`, `efc_aref` and `efc_force` within `ROW_TOL` (`tests/common`; the joint-space forces they
//! give are `tests/native_forces.rs`); and the Newton solver, started from MuJoCo's warm start, converges
//! in a few iterations, as does every warm-started solve of the control step that follows. A
//! model that asks for PGS (Humanoid) runs MuJoCo's PGS, which may stop at its iteration cap by
//! design: for it the sweeps are counted and printed instead. Regenerate the data:
//! `python scripts/mujoco_reference.py`.

// Shared by the test files, each reading its share (`tests/golden_fields.rs` checks the whole).
#[allow(dead_code)]
mod common;

use common::*;
use sim::model::{Model, Solver};
use sim::physics::native::ContactInfo;
use sim::physics::NativeWorld;
use sim::TaskId;

/// Distances, positions, frames and margins (m, or unit vectors); a few hundred times the worst
/// error measured (4e-15).
const TOL: f64 = 1e-12;
/// A state with a contact within this distance (m) of where it starts to act is skipped: there a
/// round-off difference can add or drop a contact.
const GRAZING: f64 = 1e-9;

fn gap(a: &[f64], b: &[f64]) -> f64 {
    max_abs_diff(a, b)
}

fn check(task: TaskId) {
    let g = golden(task);
    let model = Model::builtin(task).unwrap();
    let pgs = model.companion.model.solver == Solver::PGS;
    let mut world = NativeWorld::new(&model).unwrap();
    let (mut compared, mut grazing, mut contacts, mut worst, mut most_iterations, mut steps_after) = (0, 0, 0, 0.0f64, 0, 0);
    let (mut capped_solves, mut solves_after, mut iterations_after) = (0, 0, 0);
    let mut worst_rows = [0.0f64; ROW_QUANTITIES.len()];
    for s in &g.states {
        let at = format!("{} seed {} t {}", task.name(), s.seed, s.t);
        world.set_ctrl(&s.action);
        world.set_state(&s.qpos, &s.qvel, Some(&s.qacc_warmstart));
        let (iterations, converged) = world.last_solve();
        assert!(converged || pgs, "{at}: the constraint solver stopped after {iterations} iterations without converging");
        most_iterations = most_iterations.max(iterations);
        let ours: Vec<ContactInfo> = world.contacts().collect();
        let near = |dist: f64, margin: f64| (dist - margin).abs() < GRAZING;
        if ours.iter().any(|c| near(c.dist, c.includemargin)) || s.contacts.iter().any(|c| near(c.dist, c.includemargin)) {
            grazing += 1;
            continue;
        }
        compared += 1;
        assert_eq!(ours.len(), s.contacts.len(), "{at}: {} contacts, MuJoCo {}", ours.len(), s.contacts.len());
        let mut used = vec![false; ours.len()];
        for theirs in &s.contacts {
            // The closest unused contact of the same pair (a pair can have two).
            let best = ours
                .iter()
                .enumerate()
                .filter(|(k, c)| !used[*k] && c.geom == theirs.geom)
                .min_by(|a, b| gap(&a.1.pos, &theirs.pos).total_cmp(&gap(&b.1.pos, &theirs.pos)))
                .unwrap_or_else(|| panic!("{at}: MuJoCo's contact between geoms {:?} is missing", theirs.geom));
            used[best.0] = true;
            let c = best.1;
            let e = [
                (c.dist - theirs.dist).abs(),
                gap(&c.pos, &theirs.pos),
                gap(&c.frame, &theirs.frame),
                (c.includemargin - theirs.includemargin).abs(),
            ];
            assert!(
                e.iter().all(|x| *x <= TOL),
                "{at}: contact {:?} differs (dist, pos, frame, margin errors {e:?})\nours {c:?}\nMuJoCo dist {} pos {:?} frame {:?}",
                c.geom,
                theirs.dist,
                theirs.pos,
                theirs.frame
            );
            assert_eq!(c.dim, theirs.dim, "{at}: contact {:?} dim", c.geom);
            worst = e.iter().fold(worst, |a, b| a.max(*b));
            contacts += 1;
        }
        let rows = world.row_counts();
        assert_eq!(
            (rows.frictionloss, rows.limit, rows.contact),
            (s.rows.frictionloss, s.rows.limit, s.rows.contact),
            "{at}: constraint rows (friction loss, limit, contact)"
        );
        let e = row_errors(&world, s, &at);
        for (w, x) in worst_rows.iter_mut().zip(e) {
            *w = w.max(x);
        }
        // The control step from here: its warm-started solves (every stage's) converge too.
        for _ in 0..g.model.frame_skip {
            world.step().unwrap();
        }
        let (solves, iterations) = world.solver_work();
        assert_eq!(solves, g.model.frame_skip * if model.companion.model.integrator == sim::model::Integrator::RK4 { 4 } else { 1 });
        iterations_after += iterations;
        if pgs {
            capped_solves += world.unconverged_solves();
        } else {
            assert_eq!(world.unconverged_solves(), 0, "{at}: a solve of the next control step stopped short of the minimiser");
        }
        steps_after += g.model.frame_skip;
        solves_after += solves;
    }
    if pgs {
        println!(
            "{}: {compared} states compared ({contacts} contacts, worst error {worst:.1e}), {grazing} grazing states skipped, PGS at the states took at most {most_iterations} sweeps; the {solves_after} solves of the {steps_after} physics steps after them took {:.1} sweeps on average ({:.0} per physics step), {capped_solves} ran to the cap of {}",
            task.name(),
            iterations_after as f64 / solves_after as f64,
            iterations_after as f64 / steps_after as f64,
            model.companion.model.iterations
        );
        assert!(most_iterations <= model.companion.model.iterations, "{}: PGS ran {most_iterations} sweeps, past its cap", task.name());
    } else {
        println!(
            "{}: {compared} states compared ({contacts} contacts, worst error {worst:.1e}), {grazing} grazing states skipped, solves at the states converged in at most {most_iterations} iterations, the {steps_after} physics steps after them converged at every solve ({:.1} iterations on average)",
            task.name(),
            iterations_after as f64 / solves_after as f64
        );
        assert!(most_iterations <= 12, "{}: a solve at a recorded state took {most_iterations} Newton iterations", task.name());
    }
    let named: Vec<String> = ROW_QUANTITIES.iter().zip(worst_rows).map(|(q, w)| format!("{q} {w:.1e}")).collect();
    println!("{}: constraint rows against MuJoCo's, worst over the compared states: {}", task.name(), named.join(", "));
    for ((q, w), tol) in ROW_QUANTITIES.iter().zip(worst_rows).zip(ROW_TOL) {
        assert!(w <= tol, "{}: the rows' {q} differ from MuJoCo's by {w:.1e}, above {tol:.0e}", task.name());
    }
    assert!(compared * 10 >= g.states.len() * 9, "{}: only {compared} of {} states compared", task.name(), g.states.len());
}

test_each_task!(check);
