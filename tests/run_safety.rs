//! End-to-end tests that runs are never lost or mixed up (issue 14): two runs started at once get
//! two folders; a run killed at every boundary of a checkpoint (through the writer's abort hook,
//! not by timing) resumes exactly; damaged checkpoints are refused by name; a progress row cut by
//! a kill is dropped on resume; checkpoints come at least every tenth of a run; an unwritable run
//! folder is refused before any work; settings are checked before a folder is made; `plot` copes
//! with incomplete runs; errors say what was wrong once; the run ends with a summary.

mod common;

use common::*;
use std::path::Path;
use std::process::Output;

/// Runs `args` with the abort hook at `point@step`; checks that the hook stopped it.
fn run_killed_at(args: &[String], point: &str, step: u64) {
    let out = d2pc().args(args).env("D2PC_TEST_ABORT_AT", format!("{point}@{step}")).output().unwrap();
    assert!(!out.status.success(), "{point}@{step}: the hook did not stop the run: {}", String::from_utf8_lossy(&out.stderr));
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(
        out.status.signal(),
        Some(6),
        "{point}@{step}: killed by SIGABRT, as the hook does: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn resume(dir: &Path) -> Output {
    d2pc().args(["train", "--resume", dir.to_str().unwrap()]).output().unwrap()
}

fn resume_ok(dir: &Path) -> String {
    let out = resume(dir);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{err}");
    err
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn two_runs_started_at_once_get_two_folders() {
    let out = tmp("simultaneous");
    let args = |_: ()| {
        let mut a: Vec<String> = [
            "train",
            "--env",
            "inverted_double_pendulum",
            "--algo",
            "td3",
            "--steps",
            "400",
            "--warmup-steps",
            "100",
            "--eval-every",
            "100",
            "--eval-episodes",
            "1",
            "--out",
        ]
        .map(String::from)
        .to_vec();
        a.push(out.display().to_string());
        a.extend(SMALL.map(String::from));
        a
    };
    // The same stamp for both: their generated names collide for sure, as within one second.
    let children: Vec<_> = (0..2)
        .map(|_| d2pc().args(args(())).env("D2PC_TEST_RUN_STAMP", "1700000000").stderr(std::process::Stdio::piped()).spawn().unwrap())
        .collect();
    for child in children {
        let result = child.wait_with_output().unwrap();
        assert!(result.status.success(), "{}", stderr(&result));
    }
    let mut runs: Vec<String> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    runs.sort();
    assert_eq!(runs, ["inverted_double_pendulum-td3-seed0-1700000000", "inverted_double_pendulum-td3-seed0-1700000000-2"]);
    let rows: Vec<Vec<String>> = runs.iter().map(|r| deterministic_rows(&out.join(r))).collect();
    assert_eq!(rows[0].len(), 4, "one row per evaluation, none from the other run: {:?}", rows[0]);
    assert_eq!(rows[0], rows[1], "the same settings and seed give the same numbers");
}

/// Every instant of a checkpoint's writing at which a kill leaves something different behind.
const BOUNDARIES: [&str; 14] = [
    "agent.safetensors:half",
    "agent.safetensors",
    "buffer.safetensors:half",
    "buffer.safetensors",
    "policy.safetensors:half",
    "policy.safetensors",
    "policy.json:half",
    "policy.json",
    "state.json:half",
    "state.json",
    "manifest.json:half",
    "manifest.json",
    "switch",
    "cleanup",
];

#[test]
fn a_run_killed_at_any_boundary_of_a_checkpoint_resumes_exactly() {
    let whole = tmp("boundary-whole");
    run_ok(&train_args(&whole, "1500"));
    let expected = deterministic_rows(&whole);
    // The regular checkpoint at 1000 (which ends the episode) and the one between regular ones at
    // 650 (a tenth of the run after the one at 500; the episode goes on).
    for (step, previous) in [(1000, 950), (650, 500)] {
        for point in BOUNDARIES {
            let dir = tmp(&format!("boundary-{step}-{}", point.replace([':', '.'], "-")));
            run_killed_at(&train_args(&dir, "1500"), point, step);
            // Until the link is switched the previous checkpoint is the run's, whole.
            let at = if point == "cleanup" { step } else { previous };
            assert_eq!(checkpoint_state(&dir)["step"], at, "{point}@{step}");
            resume_ok(&dir);
            assert_eq!(deterministic_rows(&dir), expected, "{point}@{step}: the resumed run differs from the uninterrupted one");
        }
    }
}

/// Flips the last byte of `path`.
fn flip_last_byte(path: &Path) {
    let mut bytes = std::fs::read(path).unwrap();
    *bytes.last_mut().unwrap() ^= 0x5a;
    std::fs::write(path, bytes).unwrap();
}

/// Writes NaN over the first value of tensor `name` in a safetensors file and records the file's
/// new checksum in its checkpoint's manifest, as if the NaN had been saved.
fn save_nan_into(checkpoint: &Path, file: &str, name: &str) {
    let path = checkpoint.join(file);
    let mut bytes = std::fs::read(&path).unwrap();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    let start = 8 + n + header[name]["data_offsets"][0].as_u64().unwrap() as usize;
    bytes[start..start + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    std::fs::write(&path, &bytes).unwrap();
    let manifest_path = checkpoint.join("manifest.json");
    let mut manifest: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&manifest_path).unwrap()).unwrap();
    let entry = manifest["files"].as_array_mut().unwrap().iter_mut().find(|f| f["name"] == file).unwrap();
    entry["crc32"] = format!("{:08x}", crc32fast::hash(&bytes)).into();
    std::fs::write(&manifest_path, serde_json::to_string(&manifest).unwrap()).unwrap();
}

#[test]
fn a_damaged_checkpoint_is_refused_by_name_and_left_as_it_is() {
    let fresh = |name: &str| {
        let dir = tmp(name);
        run_ok(&train_args(&dir, "500"));
        dir
    };
    let refused = |dir: &Path, words: &[&str]| {
        let before = snapshot(dir);
        for out in [resume(dir), d2pc().args(["eval", dir.to_str().unwrap(), "--episodes", "1"]).output().unwrap()] {
            let err = stderr(&out);
            assert!(!out.status.success() && words.iter().all(|w| err.contains(w)), "expected {words:?} in: {err}");
        }
        assert!(snapshot(dir) == before, "a refused checkpoint was changed");
    };
    // Flipped bytes in the weights.
    let dir = fresh("damaged-weights");
    flip_last_byte(&dir.join("checkpoints/agent.safetensors"));
    refused(&dir, &["agent.safetensors is damaged", "CRC-32"]);
    // One changed digit of the generator state.
    let dir = fresh("damaged-state");
    let state = dir.join("checkpoints/state.json");
    let text = std::fs::read_to_string(&state).unwrap();
    let at = text.find("\"rng\"").unwrap() + text[text.find("\"rng\"").unwrap()..].find(|c: char| c.is_ascii_digit()).unwrap();
    let digit = text.as_bytes()[at];
    let changed = format!("{}{}{}", &text[..at], if digit == b'7' { '8' } else { '7' }, &text[at + 1..]);
    std::fs::write(&state, changed).unwrap();
    refused(&dir, &["state.json is damaged"]);
    // NaN weights, saved as such (the checksum matches): refused when loaded, by tensor.
    let dir = fresh("damaged-nan");
    save_nan_into(&dir.join("checkpoints"), "agent.safetensors", "actor.0.weight");
    refused(&dir, &["agent.safetensors", "actor.0.weight", "non-finite"]);
}

#[test]
fn a_progress_row_cut_by_a_kill_is_dropped_on_resume() {
    let whole = tmp("row-whole");
    run_ok(&train_args(&whole, "1500"));
    let dir = tmp("row-cut");
    // The row of step 750 cut inside its first field (`7`), the last checkpoint at 650.
    run_killed_at(&train_args(&dir, "1500"), "progress.csv:cut", 750);
    let text = std::fs::read_to_string(dir.join("progress.csv")).unwrap();
    assert!(text.ends_with("\n7"), "the hook cut the row: {text}");
    resume_ok(&dir);
    assert_eq!(deterministic_rows(&dir), deterministic_rows(&whole));
}

#[test]
fn checkpoints_come_every_tenth_of_a_run_so_a_kill_loses_at_most_that_and_eval_reads_a_running_run() {
    // The default cadence: regular checkpoints only every 50 000 steps, so every 300 steps here.
    let args = |dir: &Path| -> Vec<String> {
        let mut a: Vec<String> = [
            "train",
            "--env",
            "inverted_double_pendulum",
            "--algo",
            "td3",
            "--steps",
            "3000",
            "--warmup-steps",
            "300",
            "--eval-every",
            "250",
            "--eval-episodes",
            "2",
            "--run-dir",
        ]
        .map(String::from)
        .to_vec();
        a.push(dir.display().to_string());
        a.extend(SMALL.map(String::from));
        a
    };
    let whole = tmp("cadence-whole");
    run_ok(&args(&whole));
    let dir = tmp("cadence-killed");
    run_killed_at(&args(&dir), "step", 2000);
    assert_eq!(checkpoint_state(&dir)["step"], 1800, "the last checkpoint is at most a tenth of the run back");
    let eval = d2pc().args(["eval", dir.to_str().unwrap(), "--episodes", "1"]).output().unwrap();
    assert!(eval.status.success(), "eval reads a run killed (or running) after its first checkpoint: {}", stderr(&eval));
    resume_ok(&dir);
    assert_eq!(deterministic_rows(&dir), deterministic_rows(&whole));
    // Killed before its first checkpoint, a run resumes from the start: the same run again.
    let early = tmp("cadence-early");
    run_killed_at(&args(&early), "step", 280);
    let err = resume_ok(&early);
    assert!(err.contains("no checkpoint yet; the run starts again from step 0"), "{err}");
    assert_eq!(deterministic_rows(&early), deterministic_rows(&whole));
}

#[test]
fn an_unwritable_run_folder_is_refused_before_any_work() {
    // A file where the checkpoint folder goes: no checkpoint could be written, even as root.
    let dir = tmp("unwritable");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("checkpoints.d"), b"in the way").unwrap();
    let out = d2pc().args(train_args(&dir, "1000")).output().unwrap();
    let err = stderr(&out);
    assert!(!out.status.success() && err.contains("checkpoints.d"), "{err}");
    assert_eq!(err.matches("os error").count(), 1, "the OS error is said once: {err}");
    assert!(!dir.join("progress.csv").exists(), "the run did no work: {err}");

    // A read-only checkpoint folder of a run to resume (permission bits bind only without root).
    let dir = tmp("read-only");
    run_ok(&train_args(&dir, "1000"));
    std::fs::remove_file(dir.join("progress.csv")).unwrap();
    let store = dir.join("checkpoints.d");
    let set_mode = |mode| std::fs::set_permissions(&store, std::os::unix::fs::PermissionsExt::from_mode(mode)).unwrap();
    set_mode(0o555);
    let bits_bind = std::fs::write(store.join("probe"), b"").is_err();
    if bits_bind {
        let mut cfg = std::fs::read_to_string(dir.join("config.toml")).unwrap();
        cfg = cfg.replace("steps = 1000\n", "steps = 2000\n");
        std::fs::write(dir.join("config.toml"), cfg).unwrap();
        let out = resume(&dir);
        let err = stderr(&out);
        assert!(!out.status.success() && err.contains("checkpoints.d") && err.contains("not writable"), "{err}");
        assert!(!dir.join("progress.csv").exists(), "the resumed run did no work: {err}");
    } else {
        println!("permission bits do not stop this user (root): the read-only case is covered by the file in the way above");
    }
    set_mode(0o755);
}

#[test]
fn settings_are_checked_before_a_folder_is_made_and_printed_in_full() {
    let dir = tmp("settings");
    let train = |extra: &[&str]| {
        let mut a = vec!["train", "--env", "hopper", "--algo", "sac", "--run-dir", dir.to_str().unwrap()];
        a.extend_from_slice(extra);
        d2pc().args(a).output().unwrap()
    };
    for (extra, words) in [
        (&["--steps", "1000", "--warmup-steps", "5000"][..], "warmup_steps = 5000 is not below steps = 1000"),
        (&["--set", "actor_lr=-1"][..], "actor_lr = -1, expected a finite number > 0"),
        (&["--set", "alpha_lr=inf"][..], "alpha_lr = inf, expected a finite number > 0"),
        (&["--set", "actor_lr=nan"][..], "actor_lr = NaN, expected a finite number > 0"),
        (&["--steps", "-5"][..], "`-5` is not a whole number"),
    ] {
        let out = train(extra);
        let err = stderr(&out);
        assert!(!out.status.success() && err.contains(words), "{extra:?}: {err}");
        assert!(!err.contains("unexpected argument"), "{err}");
        assert!(!dir.exists(), "{extra:?}: a refused run created its folder");
    }
    // --set takes every key a config file takes, unset ones included; --print-config lists them
    // all with their values and meanings, and creates nothing.
    let out = train(&["--set", "target_entropy=-1", "--print-config"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let listing = String::from_utf8(out.stdout).unwrap();
    assert!(!dir.exists());
    for line in [
        "agent.target_entropy = -1.0",
        "agent.common.gamma = 0.99",
        "agent.actor_lr = 0.0003",
        "steps = 1000000",
        "max_minutes_between_checkpoints = 10.0",
        "max_steps_between_checkpoints = (unset)",
    ] {
        let found = listing.lines().find(|l| l.starts_with(line)).unwrap_or_else(|| panic!("no `{line}` in\n{listing}"));
        assert!(found.split_once("  # ").is_some_and(|(_, meaning)| meaning.len() > 5), "a meaning for {found}");
    }
    assert!(listing.lines().filter(|l| !l.starts_with('#')).count() >= 22, "every key: {listing}");
}

#[test]
fn plot_draws_runs_of_different_lengths_and_counts_distinct_seeds() {
    let out = tmp("plot-lengths");
    let args = |name: &str| {
        let mut a: Vec<String> = [
            "train",
            "--env",
            "inverted_double_pendulum",
            "--algo",
            "td3",
            "--steps",
            "400",
            "--warmup-steps",
            "100",
            "--eval-every",
            "100",
            "--eval-episodes",
            "1",
            "--run-dir",
        ]
        .map(String::from)
        .to_vec();
        a.push(out.join(name).display().to_string());
        a.extend(SMALL.map(String::from));
        a
    };
    run_ok(&args("finished"));
    run_killed_at(&args("killed"), "step", 250);
    run_killed_at(&args("early"), "step", 50);
    let svg = out.join("curves.svg");
    let plot = d2pc().args(["plot", out.to_str().unwrap(), "-o", svg.to_str().unwrap(), "--table"]).output().unwrap();
    let err = stderr(&plot);
    assert!(plot.status.success(), "{err}");
    assert!(err.contains(&format!("{} is incomplete: evaluated to step 200 of 400", out.join("killed").display())), "{err}");
    assert!(err.contains(&format!("{} has no evaluation yet", out.join("early").display())), "{err}");
    assert!(err.contains("2 runs of 1 seeds"), "{err}");
    // The curve is drawn: a line through the four evaluated steps (not an empty panel).
    let text = std::fs::read_to_string(&svg).unwrap();
    let longest = text
        .split("<polyline")
        .skip(1)
        .map(|p| p.split("points=\"").nth(1).map_or(0, |pts| pts.split('"').next().unwrap().split_whitespace().count()))
        .max()
        .unwrap_or(0);
    assert!(longest >= 4, "no curve in the panel:\n{text}");
    let table = String::from_utf8(plot.stdout).unwrap();
    assert!(table.lines().any(|l| l.starts_with("| inverted_double_pendulum | td3 | 1 |")), "one distinct seed:\n{table}");
    // The legend sits beside the panel (one panel of 720 px), and the figure says how its bands
    // summarise the seeds.
    assert!(text.starts_with("<svg width=\"1060\""), "{}", &text[..80]);
    let legend = text.split("<text").find(|t| t.contains("td3  (1 seed)")).unwrap_or_else(|| panic!("no legend entry:\n{text}"));
    let x: f64 = legend.split("x=\"").nth(1).unwrap().split('"').next().unwrap().parse().unwrap();
    assert!(x > 720.0, "the legend is outside the panel: x = {x}");
    fn content(t: &str) -> &str {
        t.split_once('>').unwrap().1.split("</text>").next().unwrap()
    }
    let words: Vec<&str> = text.split("<text").skip(1).flat_map(|t| content(t).split_whitespace()).collect();
    let convention = "Band: mean ± 1 sample standard deviation (n − 1) over seeds";
    assert!(words.join(" ").contains(convention), "the convention is named: {words:?}");
}

/// `progress.csv` as d2pc wrote it before one column per metric: the metrics packed into one
/// `metrics` column as `name=value;…`.
fn to_old_layout(text: &str) -> String {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut out = format!("{},metrics\n", header[..8].join(","));
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let metrics = header[8..].iter().zip(&cells[8..]).filter(|(_, v)| !v.is_empty());
        let packed: Vec<String> = metrics.map(|(k, v)| format!("{k}={v}")).collect();
        out += &format!("{},{}\n", cells[..8].join(","), packed.join(";"));
    }
    out
}

#[test]
fn a_run_folder_of_the_old_progress_layout_plots_and_resumes_exactly() {
    let whole = tmp("old-layout-whole");
    run_ok(&train_args(&whole, "1500"));
    let dir = tmp("old-layout");
    run_killed_at(&train_args(&dir, "1500"), "step", 1200);
    let progress = dir.join("progress.csv");
    let old = to_old_layout(&std::fs::read_to_string(&progress).unwrap());
    assert!(old.contains(";actor_loss=") || old.contains(",actor_loss="), "{old}");
    std::fs::write(&progress, &old).unwrap();
    let plot = d2pc().args(["plot", dir.to_str().unwrap(), "-o", dir.join("curves.svg").to_str().unwrap(), "--table"]).output().unwrap();
    assert!(plot.status.success(), "{}", stderr(&plot));
    let last_mean = old.lines().last().unwrap().split(',').nth(4).unwrap().parse::<f64>().unwrap();
    assert!(String::from_utf8(plot.stdout).unwrap().contains(&format!("| {last_mean:.1} |")), "the old file's evaluations are read");
    let err = resume_ok(&dir);
    assert!(err.contains("rewritten with one column per metric"), "{err}");
    assert_eq!(deterministic_rows(&dir), deterministic_rows(&whole), "the resumed run, its old rows converted, is the uninterrupted one");
}

#[test]
fn a_finished_run_says_where_its_results_are_and_how_to_look_at_them() {
    let dir = tmp("summary");
    let err = run_ok(&train_args(&dir, "500"));
    let d = dir.display();
    for words in
        ["final evaluation (step 500):".to_string(), format!("run folder: {d}"), format!("d2pc eval {d}"), format!("d2pc plot {d}")]
    {
        assert!(err.contains(&words), "no `{words}` in: {err}");
    }
    assert!(!err.contains("NaN"), "no NaN before the first episode or evaluation: {err}");
}

#[test]
fn errors_say_what_was_wrong_and_what_was_expected() {
    let not_a_run = tmp("not-a-run");
    std::fs::create_dir_all(&not_a_run).unwrap();
    for args in [vec!["eval", not_a_run.to_str().unwrap()], vec!["train", "--resume", not_a_run.to_str().unwrap()]] {
        let out = d2pc().args(&args).output().unwrap();
        let err = stderr(&out);
        assert!(
            !out.status.success() && err.contains(&format!("{} is not a run folder (no config.toml)", not_a_run.display())),
            "{args:?}: {err}"
        );
    }
    let out = d2pc().args(["eval", not_a_run.join("missing").to_str().unwrap()]).output().unwrap();
    assert!(stderr(&out).contains("missing does not exist"), "{}", stderr(&out));
    // A file error that embeds its OS error says it once (a folder where resuming writes a file).
    let dir = tmp("os-error-once");
    run_ok(&train_args(&dir, "500"));
    std::fs::create_dir_all(dir.join("progress.csv.tmp/in-the-way")).unwrap();
    let err = stderr(&resume(&dir));
    assert!(err.contains("progress.csv") && err.matches("os error").count() == 1, "{err}");
}
