//! End-to-end: the physics backend is a run's setting. `d2pc train --physics rapier` records it in
//! `config.toml` and in the portable policy; `d2pc eval` evaluates on the run's backend or on the
//! one asked for; a `config.toml` from before the native backend (no `physics` key) is a Rapier
//! run; a backend that does not exist is refused with the valid names.

mod common;

use std::path::Path;

fn d2pc(args: &[&str]) -> (bool, String, String) {
    let out = common::d2pc().args(args).output().unwrap();
    (out.status.success(), String::from_utf8(out.stdout).unwrap(), String::from_utf8(out.stderr).unwrap())
}

fn eval_physics(run: &Path, extra: &[&str]) -> String {
    let mut args = vec!["eval", run.to_str().unwrap(), "--episodes", "1"];
    args.extend_from_slice(extra);
    let (ok, out, err) = d2pc(&args);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    v["physics"].as_str().unwrap().to_string()
}

#[test]
fn the_backend_is_recorded_and_followed() {
    let dir = common::tmp("physics-choice");
    let run = dir.join("run");
    let (ok, _, err) = d2pc(&[
        "train",
        "--env",
        "inverted_double_pendulum",
        "--algo",
        "td3",
        "--steps",
        "1200",
        "--warmup-steps",
        "1000",
        "--eval-every",
        "600",
        "--eval-episodes",
        "1",
        "--physics",
        "rapier",
        "--run-dir",
        run.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(config.contains("physics = \"rapier\""), "{config}");
    let policy: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(run.join("checkpoints/policy.json")).unwrap()).unwrap();
    assert_eq!(policy["physics"], "rapier");
    assert_eq!(eval_physics(&run, &[]), "rapier");
    assert_eq!(eval_physics(&run, &["--physics", "native"]), "native");

    // A run folder from before the native backend: no `physics` key, trained on Rapier.
    let old: String = config.lines().filter(|l| !l.starts_with("physics")).map(|l| format!("{l}\n")).collect();
    std::fs::write(run.join("config.toml"), old).unwrap();
    assert_eq!(eval_physics(&run, &[]), "rapier");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_backend_that_does_not_exist_is_refused_with_the_valid_ones() {
    for args in [
        &["sim", "--env", "hopper", "--physics", "mujoco"][..],
        &["bench", "sim", "--env", "hopper", "--physics", "mujoco"],
        &["train", "--env", "hopper", "--algo", "sac", "--physics", "mujoco", "--print-config"],
    ] {
        let (ok, _, err) = d2pc(args);
        assert!(!ok && err.contains("mujoco") && err.contains("native") && err.contains("rapier"), "{args:?}: {err}");
    }
}
