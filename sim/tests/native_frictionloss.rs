//! Native backend: friction loss, the constraint row none of the six models uses, against MuJoCo
//! on a test-only variant of the Hopper with `frictionloss = 2` on every joint
//! (`tests/golden/models/hopper_frictionloss.*` and `tests/golden/hopper_frictionloss.json`,
//! written by `models/mjcf2urdf.py` and `scripts/mujoco_reference.py`). At each recorded state the
//! constraint rows by type and `qacc`, `qfrc_constraint` equal MuJoCo's, and one control step
//! lands on MuJoCo's velocities (median `e` ≤ 1e-13, every state ≤ 1e-12), with some dofs slipping
//! (force at its bound) and others stuck: the Huber cost of the
//! friction rows, their zones and breakpoints in the line search, solved to MuJoCo's answer.

mod common;

use common::*;
use sim::physics::NativeWorld;

#[test]
fn friction_loss_rows_solve_to_mujocos_answer() {
    let (g, model) = golden_variant("hopper_frictionloss");
    let mut world = NativeWorld::new(&model).unwrap();
    let scale = (g.states.iter().map(|s| norm(s.next_qvel.iter().zip(&s.qvel).map(|(a, b)| a - b)).powi(2)).sum::<f64>()
        / g.states.len() as f64)
        .sqrt();
    let (mut errors, mut worst_qacc, mut with_friction, mut slipping, mut stuck) = (Vec::new(), 0.0f64, 0, 0, 0);
    for s in &g.states {
        let at = format!("seed {} t {}", s.seed, s.t);
        world.set_ctrl(&s.action);
        world.set_state(&s.qpos, &s.qvel);
        let rows = world.row_counts();
        assert_eq!((rows.frictionloss, rows.limit, rows.contact), (s.rows.frictionloss, s.rows.limit, s.rows.contact), "{at}: rows");
        with_friction += (rows.frictionloss > 0) as usize;
        slipping += rows.frictionloss_at_bound;
        stuck += rows.frictionloss - rows.frictionloss_at_bound;
        let qacc_scale = 1.0 + s.qacc.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        worst_qacc = worst_qacc.max(max_abs_diff(world.qacc(), &s.qacc) / qacc_scale);
        let force_scale = 1.0 + s.qfrc_constraint.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        assert!(
            max_abs_diff(world.qfrc_constraint(), &s.qfrc_constraint) <= 1e-10 * force_scale,
            "{at}: qfrc_constraint {:?} vs {:?}",
            world.qfrc_constraint(),
            s.qfrc_constraint
        );
        for _ in 0..g.model.frame_skip {
            world.step().unwrap();
        }
        assert_eq!(world.unconverged_solves(), 0, "{at}: a solve of the control step stopped short of the minimiser");
        errors.push(norm(world.qvel().iter().zip(&s.next_qvel).map(|(a, b)| a - b)) / scale);
    }
    let (median, worst) = (quantile(&mut errors.clone(), 0.5), quantile(&mut errors, 1.0));
    println!("hopper_frictionloss: {} states ({with_friction} with friction rows; {slipping} rows slipping, {stuck} stuck), qacc within {worst_qacc:.1e}, one-step e median {median:.1e}, worst {worst:.1e}", g.states.len());
    assert_eq!(with_friction, g.states.len(), "every state has friction-loss rows");
    assert!(slipping > 0 && stuck > 0, "{slipping} friction rows slipping, {stuck} stuck: both zones are exercised");
    assert!(worst_qacc <= 1e-12, "qacc differs by {worst_qacc:.1e}");
    assert!(median <= 1e-13 && worst <= 1e-12, "one-step error median {median:.1e}, worst {worst:.1e}");
}
