//! A run's folder: claimed atomically under a name no other run can take, checked writable before
//! any work starts, and recognised (or refused, saying why) when a command is given one back.

use crate::checkpoint;
use crate::run_config::RunConfig;
use anyhow::{bail, Context, Result};
use std::io::{ErrorKind, Write};
use std::path::{Path, PathBuf};

/// The settings file that makes a folder a run folder.
pub const CONFIG: &str = "config.toml";

/// Makes a new folder `<out>/<base>-<stamp>` (`-2`, `-3`, … appended when another run took that
/// name first: the folder is created exclusively, so two runs never share one) and claims it with
/// `cfg`'s config.toml.
pub fn create_named(out: &Path, base: &str, cfg: &RunConfig) -> Result<PathBuf> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let stem = format!("{base}-{}", crate::test_hooks::run_stamp());
    for k in 1..10_000 {
        let dir = if k == 1 { out.join(&stem) } else { out.join(format!("{stem}-{k}")) };
        match std::fs::create_dir(&dir) {
            Ok(()) => {
                claim(&dir, cfg)?;
                return Ok(dir);
            }
            Err(e) if e.kind() == ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e).with_context(|| format!("cannot create {}", dir.display())),
        }
    }
    bail!("{}: every name {stem}-<k> is taken", out.display())
}

/// Claims `dir` (made if needed) for a new run with `cfg`'s config.toml, refusing a folder that
/// already holds a run unless `force`, which first removes it.
pub fn create_at(dir: &Path, cfg: &RunConfig, force: bool) -> Result<()> {
    if force && dir.exists() {
        std::fs::remove_dir_all(dir).with_context(|| format!("cannot clear {}", dir.display()))?;
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    claim(dir, cfg)
}

/// Writes config.toml only if it does not exist yet: of two runs started in one folder, one
/// gets it and the other is refused.
fn claim(dir: &Path, cfg: &RunConfig) -> Result<()> {
    let path = dir.join(CONFIG);
    let mut file = match std::fs::File::create_new(&path) {
        Ok(f) => f,
        Err(e) if e.kind() == ErrorKind::AlreadyExists => {
            bail!("{} already holds a run: use --resume to continue it or --force to overwrite it", dir.display())
        }
        Err(e) => return Err(e).with_context(|| format!("cannot create {}", path.display())),
    };
    file.write_all(toml::to_string(cfg)?.as_bytes())
        .and_then(|()| file.sync_all())
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Checks that the run folder and its checkpoint store take new files, so that a run fails now
/// rather than at its first checkpoint.
pub fn check_writable(dir: &Path) -> Result<()> {
    let store = dir.join(checkpoint::STORE);
    std::fs::create_dir_all(&store)
        .with_context(|| format!("cannot create {}: the run could not write its checkpoints", store.display()))?;
    for folder in [dir, store.as_path()] {
        let probe = folder.join(format!(".write-test-{}", std::process::id()));
        std::fs::File::create(&probe)
            .and_then(|mut f| f.write_all(b"probe"))
            .and_then(|()| std::fs::remove_file(&probe))
            .with_context(|| format!("{} is not writable: the run could not write its progress and checkpoints", folder.display()))?;
    }
    Ok(())
}

/// `dir` as a run folder: the error says what it is instead when it is not one.
pub fn existing(dir: &Path) -> Result<&Path> {
    if !dir.exists() {
        bail!("{} does not exist", dir.display());
    }
    if !dir.is_dir() {
        bail!("{} is not a run folder (it is a file)", dir.display());
    }
    if !dir.join(CONFIG).exists() {
        bail!("{} is not a run folder (no {CONFIG})", dir.display());
    }
    Ok(dir)
}

/// The run's settings from its config.toml.
pub fn config(dir: &Path) -> Result<RunConfig> {
    RunConfig::load(&existing(dir)?.join(CONFIG))
}
