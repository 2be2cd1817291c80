//! End-to-end tests of `d2pc sim`: the JSON Lines contract of the simulator issue.

use std::io::Write;
use std::process::{Command, Stdio};

fn run(env: &str, input: &str) -> (bool, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_d2pc"))
        .args(["sim", "--env", env])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    (out.status.success(), String::from_utf8(out.stdout).unwrap(), String::from_utf8(out.stderr).unwrap())
}

fn field(line: &str, key: &str) -> Vec<f64> {
    let v: serde_json::Value = serde_json::from_str(line).unwrap();
    v[key].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn identical_requests_get_identical_answers_and_rollouts_continue() {
    let state = r#"{"qpos": [0, 1.25, 0, 0, 0, 0], "qvel": [0.1, 0, 0, 0, 0, 0], "action": [0.5, -0.5, 0.2]}"#;
    let input = format!("{state}\n{state}\n{{\"action\": [0, 0, 0]}}\n{{\"qpos\": [0, 1.25, 0, 0, 0, 0], \"qvel\": [0, 0, 0, 0, 0, 0]}}\n");
    let (ok, out, err) = run("hopper", &input);
    assert!(ok, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 4, "one answer per request");
    assert_eq!(lines[0], lines[1], "identical requests must get bit-identical answers");
    assert_ne!(field(lines[2], "qpos"), field(lines[1], "qpos"), "an action-only request continues the rollout");
    assert_eq!(field(lines[3], "qvel"), vec![0.0; 6], "a request without action answers the state it set");
    assert_eq!(field(lines[0], "qpos").len(), 6);
    assert_eq!(field(lines[0], "obs").len(), 11);
    let stepped: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
    assert!(stepped["reward"].is_f64() && stepped["terminated"].is_boolean() && stepped["info"]["reward_ctrl"].is_f64());
    let state_only: serde_json::Value = serde_json::from_str(lines[3]).unwrap();
    assert!(state_only.get("reward").is_none() && field(lines[3], "obs").len() == 11);
}

#[test]
fn bad_lines_are_reported_with_their_number() {
    let (ok, out, err) = run("Hopper-v5", "{\"action\": [0, 0, 0]}\nnot json\n");
    assert!(!ok);
    assert_eq!(out.lines().count(), 1, "the good line before the bad one is answered");
    assert!(err.contains("line 2"), "{err}");
    let (ok, _, err) = run("hopper", "{\"action\": [0, 0]}\n");
    assert!(!ok && err.contains("line 1") && err.contains("expected 3"), "{err}");
    let (ok, _, err) = run("hopper", "{\"action\": [0, 0, \"x\"]}\n");
    assert!(!ok && err.contains("line 1"), "{err}");
    let (ok, _, err) = run("hopper", "{\"qpos\": [0, 1.25, 0, 0, 0, 0], \"qvel\": [0, 0, 0, 0, 0, 1e999]}\n");
    assert!(!ok && err.contains("line 1"), "{err}");
}

#[test]
fn unknown_task_lists_the_known_ones() {
    let (ok, _, err) = run("cartpole", "");
    assert!(!ok && err.contains("cartpole") && err.contains("half_cheetah") && err.contains("inverted_double_pendulum"), "{err}");
}
