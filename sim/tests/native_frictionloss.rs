//! Native backend: friction loss, the constraint row none of the six models uses, against MuJoCo
//! on test-only variants of the Hopper with `frictionloss = 2` on every joint, solved by Newton
//! and by PGS (`tests/golden/models/hopper_frictionloss{,_pgs}.*` and
//! `tests/golden/hopper_frictionloss{,_pgs}.json`, written by `models/mjcf2urdf.py` and
//! `scripts/mujoco_reference.py`). At each recorded state the
//! constraint rows, row by row (`row_errors` of `tests/common`), and `qacc`, `qfrc_bias`, `qfrc_constraint` and `cfrc_ext` equal
//! MuJoCo's (`max |ours − MuJoCo| / (1 + max |MuJoCo|)`: `qacc` within 1e-12, the others within
//! `TOL`; `cfrc_ext` as in `tests/native_forces.rs`), and one control step lands on MuJoCo's
//! velocities (median `e` ≤ 1e-13, every state ≤ 1e-12) and positions (`TOL`), with some dofs slipping
//! (force at its bound) and others stuck: the Huber cost of the
//! friction rows, their zones and breakpoints in the line search, solved to MuJoCo's answer; under
//! PGS, the friction rows' box projection, stopped where MuJoCo's stops.

// Shared by the test files, each reading its share (`tests/golden_fields.rs` checks the whole).
#[allow(dead_code)]
mod common;

use common::*;
use sim::physics::NativeWorld;

/// `qfrc_bias`, `qfrc_constraint`, `cfrc_ext` and the new `qpos`, relative to the quantity's
/// scale: 50–80× the worst error measured (1.3e-15, 1.7e-13, 2.1e-13, 1.3e-16).
const TOL: [f64; 4] = [1e-13, 1e-11, 1e-11, 1e-14];
const QUANTITIES: [&str; 4] = ["qfrc_bias", "qfrc_constraint", "cfrc_ext", "the new qpos"];

#[test]
fn friction_loss_rows_solve_to_mujocos_answer() {
    check("hopper_frictionloss");
}

#[test]
fn friction_loss_rows_under_pgs_stop_where_mujocos_stop() {
    check("hopper_frictionloss_pgs");
}

fn check(variant: &str) {
    let (g, model) = golden_variant(variant);
    assert_eq!(g.task, variant);
    let newton = !variant.ends_with("_pgs");
    assert!(g.generator.starts_with("scripts/mujoco_reference.py"), "{}", g.generator);
    let mut world = NativeWorld::new(&model).unwrap();
    // `cfrc_ext` at the state itself: after one Euler step.
    let mut stepped = euler_world(&model);
    let scale = (g.states.iter().map(|s| norm(s.next_qvel.iter().zip(&s.qvel).map(|(a, b)| a - b)).powi(2)).sum::<f64>()
        / g.states.len() as f64)
        .sqrt();
    let (mut errors, mut worst_qacc, mut with_friction, mut slipping, mut stuck) = (Vec::new(), 0.0f64, 0, 0, 0);
    // Worst errors of qfrc_bias, qfrc_constraint, cfrc_ext and the new qpos.
    let mut worst_of = [0.0f64; 4];
    let mut with_contact_forces = 0;
    let mut worst_rows = [0.0f64; ROW_QUANTITIES.len()];
    for s in &g.states {
        let at = format!("seed {} t {}", s.seed, s.t);
        world.set_ctrl(&s.action);
        world.set_state(&s.qpos, &s.qvel, Some(&s.qacc_warmstart));
        let rows = world.row_counts();
        assert_eq!((rows.frictionloss, rows.limit, rows.contact), (s.rows.frictionloss, s.rows.limit, s.rows.contact), "{at}: rows");
        let row_e = row_errors(&world, s, &at);
        for (w, x) in worst_rows.iter_mut().zip(row_e) {
            *w = w.max(x);
        }
        with_friction += (rows.frictionloss > 0) as usize;
        slipping += rows.frictionloss_at_bound;
        stuck += rows.frictionloss - rows.frictionloss_at_bound;
        worst_qacc = worst_qacc.max(rel_error(world.qacc(), &s.qacc));
        euler_step_at(&mut stepped, &world, s, &at);
        with_contact_forces += s.cfrc_ext.iter().any(|f| *f != 0.0) as usize;
        let e = [
            rel_error(world.qfrc_bias(), &s.qfrc_bias),
            rel_error(world.qfrc_constraint(), &s.qfrc_constraint),
            rel_error(&flat(stepped.cfrc_ext()), &s.cfrc_ext),
        ];
        for _ in 0..g.model.frame_skip {
            world.step().unwrap();
        }
        if newton {
            assert_eq!(world.unconverged_solves(), 0, "{at}: a solve of the control step stopped short of the minimiser");
        }
        errors.push(norm(world.qvel().iter().zip(&s.next_qvel).map(|(a, b)| a - b)) / scale);
        let e = [e[0], e[1], e[2], rel_error(world.qpos(), &s.next_qpos)];
        for k in 0..4 {
            assert!(
                e[k] <= TOL[k],
                "{at}: {} differs from MuJoCo's by {:.2e} of its scale (tolerance {:.0e})",
                QUANTITIES[k],
                e[k],
                TOL[k]
            );
            worst_of[k] = worst_of[k].max(e[k]);
        }
    }
    let (median, worst) = (quantile(&mut errors.clone(), 0.5), quantile(&mut errors, 1.0));
    println!(
        "{variant}: {} states ({with_friction} with friction rows; {slipping} rows slipping, {stuck} stuck; {with_contact_forces} with contact forces), qacc within {worst_qacc:.1e}, qfrc_bias {:.1e}, qfrc_constraint {:.1e}, cfrc_ext {:.1e}, new qpos {:.1e} (worst, of the scale), one-step e median {median:.1e}, worst {worst:.1e}",
        g.states.len(),
        worst_of[0],
        worst_of[1],
        worst_of[2],
        worst_of[3]
    );
    let named: Vec<String> = ROW_QUANTITIES.iter().zip(worst_rows).map(|(q, w)| format!("{q} {w:.1e}")).collect();
    println!("{variant}: constraint rows against MuJoCo's, worst: {}", named.join(", "));
    for ((q, w), tol) in ROW_QUANTITIES.iter().zip(worst_rows).zip(ROW_TOL) {
        assert!(w <= tol, "{variant}: the rows' {q} differ from MuJoCo's by {w:.1e}, above {tol:.0e}");
    }
    assert_eq!(with_friction, g.states.len(), "every state has friction-loss rows");
    assert!(slipping > 0 && stuck > 0, "{slipping} friction rows slipping, {stuck} stuck: both zones are exercised");
    assert!(worst_qacc <= 1e-12, "qacc differs by {worst_qacc:.1e}");
    assert!(median <= 1e-13 && worst <= 1e-12, "one-step error median {median:.1e}, worst {worst:.1e}");
}
