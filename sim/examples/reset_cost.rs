//! What resetting a world costs, per backend: `cargo run --release -p d2pc-sim --example reset_cost`.
//!
//! `set_state` on the Rapier backend restores a snapshot of the freshly built world and writes the
//! state; before, it rebuilt the world from the model (`RapierWorld::new`, timed here as "rebuild").
//! On the native backend it copies the state and runs one forward pass.

use sim::model::Model;
use sim::physics::{Physics, RapierWorld, World};
use sim::TaskId;
use std::time::Instant;

fn per_call(n: usize, mut f: impl FnMut()) -> f64 {
    let start = Instant::now();
    for _ in 0..n {
        f();
    }
    start.elapsed().as_secs_f64() / n as f64 * 1e6
}

fn main() {
    println!("| task | Rapier rebuild (µs) | Rapier set_state (µs) | native set_state (µs) |");
    println!("| --- | ---: | ---: | ---: |");
    for task in TaskId::ALL {
        let model = Model::builtin(task).unwrap();
        let qpos: Vec<f64> = model.companion.joint.iter().flat_map(|j| j.qpos0.clone()).collect();
        let qvel = vec![0.01; model.companion.model.nv];
        let rebuild = per_call(200, || drop(RapierWorld::for_model(model.clone()).unwrap()));
        let mut rapier = World::new(model.clone(), Physics::Rapier).unwrap();
        let restore = per_call(2000, || rapier.set_state(&qpos, &qvel).unwrap());
        let mut native = World::new(model.clone(), Physics::Native).unwrap();
        let forward = per_call(20000, || native.set_state(&qpos, &qvel).unwrap());
        println!("| {} | {rebuild:.1} | {restore:.1} | {forward:.2} |", task.name());
    }
}
