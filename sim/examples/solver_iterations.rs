use rand::{Rng, SeedableRng};
fn main() {
    for task in sim::TaskId::ALL {
        let model = sim::model::Model::builtin(task).unwrap();
        let ranges: Vec<[f64; 2]> = model.companion.actuator.iter().map(|a| a.ctrlrange).collect();
        let mut w = sim::physics::NativeWorld::new(&model).unwrap();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
        let mut hist = [0usize; 12];
        let mut rows = 0usize;
        for k in 0..20000 {
            if k % 5 == 0 { let a: Vec<f64> = ranges.iter().map(|r| rng.random_range(r[0]..r[1])).collect(); w.set_ctrl(&a); }
            w.step().unwrap();
            hist[w.solver_iterations().min(11)] += 1;
            let c = w.row_counts(); rows += c.limit + c.contact;
        }
        println!("{}: iterations histogram {:?}, mean rows {:.1}", task.name(), hist, rows as f64 / 20000.0);
    }
}
