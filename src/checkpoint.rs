//! A run's checkpoints, each one unit. A checkpoint's files are written into a fresh folder
//! `checkpoints.d/step-<N>/`, each synced, then `manifest.json` with every file's length and
//! CRC-32; it becomes the run's checkpoint when the `checkpoints` link is switched to it by one
//! rename. Until then the previous checkpoint is the run's, untouched, so a kill at any instant
//! leaves one complete checkpoint; after it the previous one is removed (a replay buffer can take
//! gigabytes). A reader resolves the link once and verifies each file against the manifest,
//! naming the one that is damaged.

use crate::test_hooks;
use anyhow::{bail, ensure, Context, Result};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The link to the run's checkpoint (so `checkpoints/policy.json` is always the current one's).
pub const LINK: &str = "checkpoints";
/// The folder of checkpoint folders.
pub const STORE: &str = "checkpoints.d";
/// The manifest, written last.
const MANIFEST: &str = "manifest.json";
/// What a manifest's `format` says.
const FORMAT: &str = "d2pc checkpoint 1";

/// What a checkpoint holds: its step and, for each file, the length and checksum it must have.
#[derive(Serialize, Deserialize)]
struct Manifest {
    format: String,
    step: u64,
    files: Vec<FileEntry>,
}

#[derive(Serialize, Deserialize)]
struct FileEntry {
    name: String,
    bytes: u64,
    /// CRC-32 (IEEE) of the file, 8 hex digits.
    crc32: String,
}

fn crc32(bytes: &[u8]) -> String {
    format!("{:08x}", crc32fast::hash(bytes))
}

/// Writes `bytes` to a new file `path` and syncs it; with the abort hook it stops half-way.
fn write_synced(path: &Path, bytes: &[u8], step: u64) -> Result<()> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default();
    let mut f = std::fs::File::create_new(path).with_context(|| format!("cannot create {}", path.display()))?;
    if test_hooks::armed(&format!("{name}:half"), step) {
        f.write_all(&bytes[..bytes.len() / 2]).and_then(|()| f.sync_all()).ok();
        std::process::abort();
    }
    f.write_all(bytes).and_then(|()| f.sync_all()).with_context(|| format!("cannot write {}", path.display()))?;
    test_hooks::abort_if(name, step);
    Ok(())
}

fn sync_dir(dir: &Path) -> Result<()> {
    std::fs::File::open(dir).and_then(|d| d.sync_all()).with_context(|| format!("cannot sync {}", dir.display()))
}

/// A checkpoint being written: files go into its own folder, and nothing of the run's current
/// checkpoint changes until [`Writer::commit`].
pub struct Writer {
    run: PathBuf,
    name: String,
    dir: PathBuf,
    step: u64,
    files: Vec<FileEntry>,
}

impl Writer {
    /// Starts the checkpoint of `step` in the run folder `run`: a fresh `checkpoints.d/step-<step>/`
    /// (one left there by a run killed before committing it is removed first).
    pub fn begin(run: &Path, step: u64) -> Result<Self> {
        let name = format!("step-{step}");
        let store = run.join(STORE);
        let dir = store.join(&name);
        if current_target(run)?.as_deref() == Some(name.as_str()) {
            bail!("{} is the run's current checkpoint and cannot be rewritten", dir.display());
        }
        if dir.exists() {
            std::fs::remove_dir_all(&dir).with_context(|| format!("cannot remove the unfinished checkpoint {}", dir.display()))?;
        }
        std::fs::create_dir_all(&store).with_context(|| format!("cannot create {}", store.display()))?;
        std::fs::create_dir(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        Ok(Self { run: run.to_path_buf(), name, dir, step, files: Vec::new() })
    }

    /// The path a file of this checkpoint gets (for error messages of serialisers).
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Writes one file of the checkpoint.
    pub fn file(&mut self, name: &str, bytes: &[u8]) -> Result<()> {
        write_synced(&self.dir.join(name), bytes, self.step)?;
        self.files.push(FileEntry { name: name.to_string(), bytes: bytes.len() as u64, crc32: crc32(bytes) });
        Ok(())
    }

    /// Writes the manifest and switches the run's `checkpoints` link to this checkpoint in one
    /// rename; then removes the checkpoint it replaces and any left unfinished by a kill.
    pub fn commit(self) -> Result<()> {
        let manifest = Manifest { format: FORMAT.to_string(), step: self.step, files: self.files };
        write_synced(&self.dir.join(MANIFEST), serde_json::to_string_pretty(&manifest)?.as_bytes(), self.step)?;
        sync_dir(&self.dir)?;
        test_hooks::abort_if("switch", self.step);
        let staged = self.run.join(format!("{LINK}.new"));
        if staged.symlink_metadata().is_ok() {
            std::fs::remove_file(&staged).with_context(|| format!("cannot remove {}", staged.display()))?;
        }
        let target = Path::new(STORE).join(&self.name);
        std::os::unix::fs::symlink(&target, &staged).with_context(|| format!("cannot create the link {}", staged.display()))?;
        let link = self.run.join(LINK);
        std::fs::rename(&staged, &link).with_context(|| format!("cannot switch {} to {}", link.display(), target.display()))?;
        sync_dir(&self.run)?;
        test_hooks::abort_if("cleanup", self.step);
        let store = self.run.join(STORE);
        for entry in std::fs::read_dir(&store).with_context(|| format!("cannot list {}", store.display()))? {
            let entry = entry?;
            if entry.file_name() != self.name.as_str() {
                std::fs::remove_dir_all(entry.path())
                    .with_context(|| format!("cannot remove the old checkpoint {}", entry.path().display()))?;
            }
        }
        Ok(())
    }
}

/// The folder name under `checkpoints.d/` that the run's `checkpoints` link names, or `None`
/// before the first checkpoint. A `checkpoints` that is not such a link is an error saying why.
fn current_target(run: &Path) -> Result<Option<String>> {
    let link = run.join(LINK);
    let meta = match link.symlink_metadata() {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", link.display())),
    };
    if meta.is_dir() {
        bail!(
            "{} is a folder, as d2pc wrote checkpoints before they had manifests: its files cannot be verified as one checkpoint, so this d2pc neither resumes nor evaluates the run (start a new run; scripts/eval_in_mujoco.py still reads its policy)",
            link.display()
        );
    }
    ensure!(meta.file_type().is_symlink(), "{} is not a link to a checkpoint folder", link.display());
    let target = std::fs::read_link(&link).with_context(|| format!("cannot read the link {}", link.display()))?;
    let name = match (target.parent(), target.file_name()) {
        (Some(parent), Some(name)) if parent == Path::new(STORE) => name.to_string_lossy().into_owned(),
        _ => bail!("{} points to {}, expected a folder in {STORE}/", link.display(), target.display()),
    };
    Ok(Some(name))
}

/// A committed checkpoint, read and verified file by file.
pub struct Checkpoint {
    dir: PathBuf,
    manifest: Manifest,
}

impl Checkpoint {
    /// The run's current checkpoint, or `None` before its first. The link is resolved once: every
    /// file read later comes from this one checkpoint (should the run replace it meanwhile, a read
    /// fails, and never mixes two checkpoints).
    pub fn current(run: &Path) -> Result<Option<Self>> {
        let Some(name) = current_target(run)? else { return Ok(None) };
        let dir = run.join(STORE).join(name);
        let path = dir.join(MANIFEST);
        let text = std::fs::read_to_string(&path).with_context(|| format!("the checkpoint {} has no readable manifest", dir.display()))?;
        let manifest: Manifest = serde_json::from_str(&text).with_context(|| format!("{}: damaged manifest", path.display()))?;
        ensure!(manifest.format == FORMAT, "{}: format `{}`, expected `{FORMAT}`", path.display(), manifest.format);
        Ok(Some(Self { dir, manifest }))
    }

    /// The step the checkpoint was taken at.
    pub fn step(&self) -> u64 {
        self.manifest.step
    }

    /// Where the checkpoint's file `name` is (for error messages of parsers).
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// The bytes of the file `name`, checked against the manifest's length and checksum.
    pub fn read(&self, name: &str) -> Result<Vec<u8>> {
        let path = self.dir.join(name);
        let entry = self
            .manifest
            .files
            .iter()
            .find(|f| f.name == name)
            .with_context(|| format!("the checkpoint {} has no {name}", self.dir.display()))?;
        let bytes = std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
        ensure!(
            bytes.len() as u64 == entry.bytes,
            "{} is damaged: {} bytes, the manifest says {}",
            path.display(),
            bytes.len(),
            entry.bytes
        );
        let sum = crc32(&bytes);
        ensure!(sum == entry.crc32, "{} is damaged: its CRC-32 is {sum}, the manifest says {}", path.display(), entry.crc32);
        Ok(bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("d2pc-checkpoint-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn write(run: &Path, step: u64, content: &[u8]) {
        let mut w = Writer::begin(run, step).unwrap();
        w.file("a.bin", content).unwrap();
        w.commit().unwrap();
    }

    #[test]
    fn a_committed_checkpoint_replaces_the_previous_one() {
        let run = run_dir("commit");
        assert!(Checkpoint::current(&run).unwrap().is_none());
        write(&run, 1, b"one");
        write(&run, 2, b"two");
        write(&run, 3, b"three");
        let ck = Checkpoint::current(&run).unwrap().unwrap();
        assert_eq!((ck.step(), ck.read("a.bin").unwrap()), (3, b"three".to_vec()));
        assert_eq!(std::fs::read(run.join("checkpoints/a.bin")).unwrap(), b"three", "the link names the current one");
        let mut kept: Vec<String> =
            std::fs::read_dir(run.join(STORE)).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        kept.sort();
        assert_eq!(kept, ["step-3"]);
    }

    #[test]
    fn an_uncommitted_checkpoint_changes_nothing_and_is_replaced() {
        let run = run_dir("uncommitted");
        write(&run, 1, b"one");
        let mut w = Writer::begin(&run, 2).unwrap();
        w.file("a.bin", b"half").unwrap();
        drop(w); // as a kill before the commit
        assert_eq!(Checkpoint::current(&run).unwrap().unwrap().read("a.bin").unwrap(), b"one");
        write(&run, 2, b"two");
        assert_eq!(Checkpoint::current(&run).unwrap().unwrap().read("a.bin").unwrap(), b"two");
    }

    #[test]
    fn a_damaged_file_is_named() {
        let run = run_dir("damaged");
        write(&run, 1, b"original");
        std::fs::write(run.join("checkpoints.d/step-1/a.bin"), b"origjnal").unwrap();
        let err = Checkpoint::current(&run).unwrap().unwrap().read("a.bin").unwrap_err().to_string();
        assert!(err.contains("a.bin is damaged") && err.contains("CRC-32"), "{err}");
        std::fs::write(run.join("checkpoints.d/step-1/a.bin"), b"short").unwrap();
        let err = Checkpoint::current(&run).unwrap().unwrap().read("a.bin").unwrap_err().to_string();
        assert!(err.contains("5 bytes, the manifest says 8"), "{err}");
    }

    #[test]
    fn the_old_layout_is_refused_with_the_reason() {
        let run = run_dir("old");
        std::fs::create_dir_all(run.join("checkpoints")).unwrap();
        let err = Checkpoint::current(&run).err().unwrap().to_string();
        assert!(err.contains("before they had manifests"), "{err}");
    }
}
