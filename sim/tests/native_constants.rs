//! Native backend, model constants: the model constants `body_invweight0` and
//! `dof_invweight0` equal MuJoCo's (`tests/golden/<task>.json`, `model`) to 1e-12 relative, for
//! all six models (measured: 4e-14 at worst, Humanoid's `dof_invweight0`). Regenerate the data:
//! `python scripts/mujoco_reference.py`.

// Shared by the test files, each reading its share (`tests/golden_fields.rs` checks the whole).
#[allow(dead_code)]
mod common;

use common::*;
use sim::model::Model;
use sim::physics::NativeWorld;
use sim::TaskId;

/// Relative; 25× the worst error measured (4e-14).
const TOL: f64 = 1e-12;

#[test]
fn invweight0_equals_mujocos() {
    for task in TaskId::ALL {
        let g = golden(task).model;
        let world = NativeWorld::new(&Model::builtin(task).unwrap()).unwrap();
        let body: Vec<f64> = world.body_invweight0().iter().flatten().copied().collect();
        for (what, ours, theirs) in [
            ("body_invweight0", body.as_slice(), g.body_invweight0.as_slice()),
            ("dof_invweight0", world.dof_invweight0(), g.dof_invweight0.as_slice()),
        ] {
            assert_eq!(ours.len(), theirs.len(), "{}: {what} length", task.name());
            let worst = ours.iter().zip(theirs).map(|(a, b)| (a - b).abs() / b.abs().max(1e-300)).fold(0.0, f64::max);
            println!("{}: {what} worst relative error {worst:.1e}", task.name());
            for (k, (a, b)) in ours.iter().zip(theirs).enumerate() {
                assert!((a - b).abs() <= TOL * b.abs(), "{}: {what}[{k}] = {a}, MuJoCo {b}", task.name());
            }
        }
    }
}
