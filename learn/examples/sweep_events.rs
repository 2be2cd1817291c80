//! The coordinate-variant sweep on the critics of real training runs: how many first-layer units
//! switch across a dimension's bins, how many are active, and what the sweep costs as that count
//! changes.
//!
//! For each run directory (a checkpoint written by `d2pc train`), the first critic `q1` is
//! evaluated at 256 states and actions drawn from the second half of the run's replay buffer. The
//! sweep is then timed with the critic's action columns `W_a` scaled by 0, ½, 1 and 2, which moves
//! the switching count and nothing else of the sweep's work (the same product, bins and steps).
//!
//! Run: `cargo run --release -p d2pc-learn --example sweep_events -- [--isa avx512|avx2|baseline] <run_dir>...`
//! (`--isa` runs that vector code instead of the CPU's widest).

use faer::{MatRef, Par};
use learn::nn::{critic_on_coordinate_variants, Activation, Mlp, VariantScratch};
use learn::rng::seeded;
use learn::vector_isa::VectorIsa;
use rand::Rng;
use std::path::Path;
use std::time::Instant;

const BATCH: usize = 256;
const BINS: usize = 20;
const HIDDEN: usize = 256;

/// A run's first critic and `BATCH` of its buffer's states and actions (column-major).
struct Sample {
    critic: Mlp<f32>,
    states: Vec<f32>,
    actions: Vec<f32>,
    s_dim: usize,
    m: usize,
}

fn load(run_dir: &Path, rng: &mut impl Rng) -> Result<Sample, String> {
    let dir = run_dir.join("checkpoints");
    let read = |name: &str| std::fs::read(dir.join(name)).map_err(|e| format!("{}: {e}", dir.join(name).display()));
    let (agent, buffer) = (read("agent.safetensors")?, read("buffer.safetensors")?);
    let shape = |bytes: &[u8], name: &str| -> Result<Vec<usize>, String> {
        let file = safetensors::SafeTensors::deserialize(bytes).map_err(|e| e.to_string())?;
        Ok(file.tensor(name).map_err(|_| format!("no tensor {name} in {}", dir.display()))?.shape().to_vec())
    };
    let input = shape(&agent, "q1.0.weight")?[1];
    let (rows, m) = match shape(&buffer, "buffer.actions")?[..] {
        [rows, m] => (rows, m),
        _ => return Err("buffer.actions is not a matrix".into()),
    };
    let s_dim = input - m;
    let mut critic = Mlp::<f32>::zeros(&[input, HIDDEN, HIDDEN, 1], Activation::Relu, Activation::Identity);
    learn::tensor_io::load_tensors_from(&dir, &agent, &mut critic.tensors_mut("q1")).map_err(|e| e.to_string())?;
    let (mut obs, mut actions) = (vec![0f32; rows * s_dim], vec![0f32; rows * m]);
    let mut targets: Vec<learn::tensor_io::TensorMut<'_>> =
        vec![("buffer.obs".into(), vec![rows, s_dim], &mut obs), ("buffer.actions".into(), vec![rows, m], &mut actions)];
    learn::tensor_io::load_tensors_from(&dir, &buffer, &mut targets).map_err(|e| e.to_string())?;
    let (mut states, mut base) = (Vec::new(), Vec::new());
    for _ in 0..BATCH {
        let k = rng.random_range(rows / 2..rows);
        states.extend_from_slice(&obs[k * s_dim..(k + 1) * s_dim]);
        base.extend_from_slice(&actions[k * m..(k + 1) * m]);
    }
    Ok(Sample { critic, states, actions: base, s_dim, m })
}

/// Mean first-layer units active at the base action, and switching across a dimension's bins.
fn unit_counts(critic: &Mlp<f32>, states: &[f32], actions: &[f32], s_dim: usize, m: usize, bins: &[f32]) -> (f64, f64) {
    let (w, b) = (critic.weight(0), critic.bias(0));
    let (mut active, mut switching) = (0usize, 0usize);
    for j in 0..BATCH {
        for o in 0..HIDDEN {
            let mut z = b[o];
            for i in 0..s_dim {
                z += w[(o, i)] * states[j * s_dim + i];
            }
            for i in 0..m {
                z += w[(o, s_dim + i)] * actions[j * m + i];
            }
            active += (z > 0.0) as usize;
            for dim in 0..m {
                let at = |bin: f32| z + w[(o, s_dim + dim)] * (bin - actions[j * m + dim]);
                switching += ((at(bins[0]) > 0.0) != (at(bins[BINS - 1]) > 0.0)) as usize;
            }
        }
    }
    (active as f64 / BATCH as f64, switching as f64 / (BATCH * m) as f64)
}

/// The fastest of 15 calls of the sweep, in milliseconds.
fn sweep_ms(critic: &Mlp<f32>, states: &[f32], actions: &[f32], s_dim: usize, m: usize, bins: &[f32], isa: Option<VectorIsa>) -> f64 {
    let sv = MatRef::from_column_major_slice(states, s_dim, BATCH);
    let av = MatRef::from_column_major_slice(actions, m, BATCH);
    let mut out = vec![0.0f32; BATCH * m * BINS];
    let mut scratch = isa.map_or_else(VariantScratch::new, VariantScratch::with_isa);
    critic_on_coordinate_variants(critic, sv, av, bins, &mut out, &mut scratch, Par::Seq);
    (0..15)
        .map(|_| {
            let start = Instant::now();
            critic_on_coordinate_variants(critic, sv, av, bins, &mut out, &mut scratch, Par::Seq);
            start.elapsed().as_secs_f64() * 1e3
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let mut runs: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: sweep_events [--isa avx512|avx2|baseline] <run_dir>...  (directories written by `d2pc train`)";
    let isa = if runs.first().is_some_and(|a| a == "--isa") {
        let isa = match runs.get(1).map(String::as_str) {
            Some("avx512") => VectorIsa::Avx512,
            Some("avx2") => VectorIsa::Avx2Fma,
            Some("baseline") => VectorIsa::Baseline,
            other => {
                eprintln!("--isa takes avx512, avx2 or baseline, not {other:?}\n{usage}");
                std::process::exit(2);
            }
        };
        if !learn::vector_isa::supports(isa) {
            eprintln!("this CPU cannot run the {isa:?} code");
            std::process::exit(2);
        }
        runs.drain(..2);
        Some(isa)
    } else {
        None
    };
    if runs.is_empty() {
        eprintln!("{usage}");
        std::process::exit(2);
    }
    let bins: Vec<f32> = (0..BINS).map(|k| -1.0 + (2 * k + 1) as f32 / BINS as f32).collect();
    let mut rng = seeded(0);
    println!("| run | S + M | active units | switching units | sweep ms at W_a × 0, ½, 1, 2 (switching units) | ns per switching unit and (state, dimension) |");
    println!("| --- | ---: | ---: | ---: | --- | ---: |");
    for run in &runs {
        let Sample { critic, states, actions, s_dim, m } = load(Path::new(run), &mut rng).unwrap_or_else(|e| {
            eprintln!("{run}: {e}");
            std::process::exit(1);
        });
        let (active, switching) = unit_counts(&critic, &states, &actions, s_dim, m, &bins);
        let mut cells = Vec::new();
        let mut points = Vec::new();
        for scale in [0.0f32, 0.5, 1.0, 2.0] {
            let mut scaled = critic.clone();
            let (weights, _) = scaled.layer_ranges(0);
            let input = s_dim + m;
            for o in 0..HIDDEN {
                for i in s_dim..input {
                    scaled.params_mut()[weights.start + o * input + i] *= scale;
                }
            }
            let (_, e) = unit_counts(&scaled, &states, &actions, s_dim, m, &bins);
            let ms = sweep_ms(&scaled, &states, &actions, s_dim, m, &bins, isa);
            cells.push(format!("{ms:.2} ({e:.1})"));
            points.push((e, ms));
        }
        // Least-squares slope of time against the switching count, per (state, dimension).
        let n = points.len() as f64;
        let (me, mt) = (points.iter().map(|p| p.0).sum::<f64>() / n, points.iter().map(|p| p.1).sum::<f64>() / n);
        let slope = points.iter().map(|p| (p.0 - me) * (p.1 - mt)).sum::<f64>() / points.iter().map(|p| (p.0 - me).powi(2)).sum::<f64>();
        let name = Path::new(run).file_name().map_or(run.clone(), |f| f.to_string_lossy().into_owned());
        println!(
            "| {name} | {s_dim} + {m} | {active:.0} | {switching:.1} | {} | {:.0} |",
            cells.join(", "),
            slope * 1e6 / (BATCH * m) as f64
        );
    }
}
