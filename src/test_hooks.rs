//! Test hooks, read from the environment once: an abort at a named point of the writers (so the
//! tests can kill a run at any instant without relying on timing) and a fixed run-folder stamp
//! (so they can make two runs contend for one name). Unset, they do nothing.

use std::sync::OnceLock;

/// `D2PC_TEST_ABORT_AT=<point>@<step>`: abort (as `kill -9` would stop the process, with no
/// clean-up) when the writer reaches `<point>` at step `<step>`. Points: `step` (the start of that
/// step), `<file>:half` (half of a checkpoint file written), `<file>` (a checkpoint file
/// complete), `manifest.json:half`, `manifest.json`, `switch` (before the `checkpoints` link is
/// switched), `cleanup` (after it), `progress.csv:cut` (a progress row cut inside its first field).
pub const ABORT_AT: &str = "D2PC_TEST_ABORT_AT";

/// `D2PC_TEST_RUN_STAMP=<n>`: the time stamp in generated run-folder names.
pub const RUN_STAMP: &str = "D2PC_TEST_RUN_STAMP";

fn abort_point() -> Option<&'static (String, u64)> {
    static POINT: OnceLock<Option<(String, u64)>> = OnceLock::new();
    POINT
        .get_or_init(|| {
            let v = std::env::var(ABORT_AT).ok()?;
            let (point, step) = v.rsplit_once('@')?;
            Some((point.to_string(), step.parse().ok()?))
        })
        .as_ref()
}

/// Whether the abort hook names `point` at `step`.
pub fn armed(point: &str, step: u64) -> bool {
    abort_point().is_some_and(|(p, s)| p == point && *s == step)
}

/// Aborts the process when the hook names `point` at `step`.
pub fn abort_if(point: &str, step: u64) {
    if armed(point, step) {
        std::process::abort();
    }
}

/// The stamp for generated run-folder names: the hook's, or seconds since the Unix epoch.
pub fn run_stamp() -> u64 {
    std::env::var(RUN_STAMP)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()))
}
