//! `d2pc._native`: the simulator's tasks for Python, under the Gymnasium classes of the `d2pc`
//! package (`python/d2pc/`), which wrap them.
//!
//! # Map
//! - [`options`]: Gymnasium's keyword arguments of each task, applied to the `sim` configs.
//! - [`core`]: [`TaskCore`](core::TaskCore), one environment as Gymnasium's `MujocoEnv` runs it
//!   (reset from NumPy's stream, step, set state), shared by both classes below.
//! - [`info`]: `sim`'s `Info` as Gymnasium's `info` dict, and batched as its vector envs batch it.
//! - [`task`]: [`Task`](task::Task), one environment, for `d2pc.envs`.
//! - [`vector`]: [`VectorTask`](vector::VectorTask), `N` environments stepped in Rust threads
//!   with the GIL released, for `d2pc.vector`.
//! - [`step_pool`]: [`StepPool`](step_pool::StepPool), the vector environment's persistent
//!   stepping threads, the caller's among them.
//! - [`error`]: `sim`'s errors as Python exceptions.
//!
//! # Differences from Gymnasium
//! - Right after `set_state`, the observation's contact forces (`cfrc_ext`) read zero, where
//!   MuJoCo's `mj_forward` leaves the last step's values in place; the next step computes them.

mod core;
mod error;
mod info;
mod options;
mod step_pool;
mod task;
mod vector;

use pyo3::prelude::*;

/// The extension module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<task::Task>()?;
    m.add_class::<vector::VectorTask>()?;
    m.add_function(wrap_pyfunction!(options::task_options, m)?)?;
    Ok(())
}
