//! The output folder is owned by one run at a time, and holds one scene's outputs.
//!
//! A run or a resume claims the folder with a lock file, `.hfdem.lock` (created exclusively;
//! it holds the process id and the scene), and gives it back when it ends, however it ends; a
//! second run or resume into a folder whose lock belongs to a live process is refused with that
//! process and scene. A lock left by a process that no longer exists (killed) is taken over.
//!
//! The folder also keeps `.hfdem-scene`, the fingerprint of the scene and mesh whose outputs it
//! holds. A fresh run into a folder holding another scene's outputs or checkpoint is refused
//! unless `--force`, which first removes the files hfdem writes there; a resume checks that the
//! checkpoint is of the folder's scene.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::run::RunError;

/// The lock file of an output folder.
pub const LOCK: &str = ".hfdem.lock";

/// The fingerprint file of an output folder.
pub const FINGERPRINT: &str = ".hfdem-scene";

/// The files a run writes into its folder, by name or prefix: what `--force` clears.
const OUTPUTS: [&str; 6] = [
    "run.pvd",
    "series.csv",
    "events.csv",
    crate::checkpoint::FILE,
    "fields_",
    "cracks_",
];

/// A claimed output folder; dropping it releases the lock.
#[derive(Debug)]
pub struct Claim {
    lock: PathBuf,
}

impl Drop for Claim {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.lock);
    }
}

/// FNV-1a, 64 bits.
pub(crate) fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The fingerprint of a scene: its text and its mesh (vertices and tetrahedra), so that a mesh
/// file changed under the same scene text counts as another scene.
pub fn fingerprint(text: &str, mesh: &hfdem_mesh::TetMesh) -> u64 {
    let mut bytes: Vec<u8> = text.as_bytes().to_vec();
    for v in &mesh.vertices {
        for c in v {
            bytes.extend_from_slice(&c.to_bits().to_le_bytes());
        }
    }
    for t in &mesh.tets {
        for i in t {
            bytes.extend_from_slice(&i.to_le_bytes());
        }
    }
    fnv1a(&bytes).max(1)
}

/// Whether process `pid` is alive (Linux: `/proc/PID` exists; elsewhere every lock is taken as
/// live).
fn alive(pid: u32) -> bool {
    if !Path::new("/proc/self").exists() {
        return true;
    }
    Path::new("/proc").join(pid.to_string()).exists()
}

/// Takes the lock of `dir` for `scene`, or says who holds it.
fn lock(dir: &Path, scene: &str) -> Result<Claim, RunError> {
    let path = dir.join(LOCK);
    let io = |source| {
        RunError::Io(hfdem_io::IoError::Folder {
            path: dir.to_path_buf(),
            source,
        })
    };
    for _ in 0..2 {
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
        {
            Ok(mut f) => {
                write!(f, "pid {}\nscene {scene}\n", std::process::id()).map_err(io)?;
                return Ok(Claim { lock: path });
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let text = std::fs::read_to_string(&path).unwrap_or_default();
                let pid = text
                    .lines()
                    .find_map(|l| l.strip_prefix("pid "))
                    .and_then(|p| p.trim().parse::<u32>().ok());
                let holder = text
                    .lines()
                    .find_map(|l| l.strip_prefix("scene "))
                    .unwrap_or("?")
                    .to_string();
                // a lock without a process id yet is one being written: live while it is young
                let young = || {
                    std::fs::metadata(&path)
                        .and_then(|m| m.modified())
                        .ok()
                        .and_then(|t| t.elapsed().ok())
                        .is_some_and(|age| age.as_secs() < 10)
                };
                match pid {
                    Some(p) if alive(p) => {
                        return Err(RunError::FolderInUse {
                            dir: dir.to_path_buf(),
                            pid: p,
                            scene: holder,
                        });
                    }
                    None if young() => {
                        return Err(RunError::FolderInUse {
                            dir: dir.to_path_buf(),
                            pid: 0,
                            scene: "(starting)".into(),
                        });
                    }
                    // a lock its process left behind (killed): taken over
                    _ => std::fs::remove_file(&path).map_err(io)?,
                }
            }
            Err(e) => return Err(io(e)),
        }
    }
    Err(io(std::io::Error::other("the lock file keeps reappearing")))
}

/// Whether `dir` holds any file a run writes.
fn has_outputs(dir: &Path) -> bool {
    output_files(dir).next().is_some()
}

fn output_files(dir: &Path) -> impl Iterator<Item = PathBuf> {
    std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name().and_then(|n| n.to_str()).is_some_and(|n| {
                OUTPUTS
                    .iter()
                    .any(|o| n == *o || (o.ends_with('_') && n.starts_with(o)))
            })
        })
}

fn read_fingerprint(dir: &Path) -> Option<u64> {
    let t = std::fs::read_to_string(dir.join(FINGERPRINT)).ok()?;
    u64::from_str_radix(t.trim(), 16).ok()
}

/// Claims `dir` for a fresh run of the scene of fingerprint `print` (`scene` names it): the
/// folder is made, locked, and — holding another scene's outputs — refused, or with `force`
/// cleared of them; then it records the fingerprint.
pub fn claim_for_run(dir: &Path, scene: &str, print: u64, force: bool) -> Result<Claim, RunError> {
    hfdem_io::ensure_writable_dir(dir)?;
    let claim = lock(dir, scene)?;
    let io = |source| {
        RunError::Io(hfdem_io::IoError::Folder {
            path: dir.to_path_buf(),
            source,
        })
    };
    let same = read_fingerprint(dir) == Some(print);
    if has_outputs(dir) && !same {
        if !force {
            return Err(RunError::FolderHoldsAnotherRun {
                dir: dir.to_path_buf(),
            });
        }
        for f in output_files(dir) {
            std::fs::remove_file(&f).map_err(io)?;
        }
    }
    hfdem_io::write_atomic(dir.join(FINGERPRINT), format!("{print:016x}\n").as_bytes())?;
    Ok(claim)
}

/// Claims `dir` to resume the checkpoint of fingerprint `print` in it (0: a checkpoint that
/// does not carry one).
pub fn claim_for_resume(dir: &Path, print: u64) -> Result<Claim, RunError> {
    hfdem_io::ensure_writable_dir(dir)?;
    let claim = lock(dir, &format!("(resume of {})", dir.display()))?;
    if let Some(folder) = read_fingerprint(dir)
        && print != 0
        && folder != print
    {
        return Err(RunError::FolderHoldsAnotherRun {
            dir: dir.to_path_buf(),
        });
    }
    Ok(claim)
}
