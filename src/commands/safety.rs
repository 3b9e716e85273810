//! What keeps a command from losing a user's files: one command per output
//! folder ([`FolderLock`]) and one Ctrl-C / SIGTERM flag for the whole
//! process ([`interrupt_flag`]), which every stage polls, so that an
//! interrupt stops `run` in whichever stage it is (docs/reliability.md).

use anyhow::{Context, bail};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// Exit code of a command stopped by Ctrl-C or SIGTERM (128 + SIGINT).
pub const INTERRUPTED: u8 = 130;

/// The lock file of a folder in use.
const LOCK: &str = ".activenem.lock";

/// The process's interrupt flag, set by Ctrl-C (SIGINT) and SIGTERM; the
/// handler is installed on the first call.
pub fn interrupt_flag() -> Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let f = flag.clone();
        // Fails only if another handler is installed (the sweep pool's,
        // which never runs in the same process as a stage).
        let _ = ctrlc::set_handler(move || f.store(true, Ordering::Relaxed));
        flag
    })
    .clone()
}

/// Whether Ctrl-C or SIGTERM has been received (installs the handler).
pub fn interrupted() -> bool {
    interrupt_flag().load(Ordering::Relaxed)
}

/// An output folder held by one command: `.activenem.lock` with the holder's
/// process id, created exclusively and removed when dropped. A lock whose
/// process is gone (killed) is taken over.
pub struct FolderLock {
    path: PathBuf,
}

impl FolderLock {
    /// Takes `dir`'s lock (creating `dir`), or says which process holds it.
    pub fn take(dir: &Path) -> anyhow::Result<Self> {
        match Self::try_take(dir)? {
            Ok(lock) => Ok(lock),
            Err(pid) => bail!(
                "{} is in use by activenem process {pid} (its lock {}): wait for it \
                 to finish, or use another folder",
                dir.display(),
                dir.join(LOCK).display()
            ),
        }
    }

    /// Takes `dir`'s lock: `Ok(Err(pid))` when a live process `pid` holds
    /// it; an error when the lock cannot be made at all (a read-only or
    /// full disk).
    pub fn try_take(dir: &Path) -> anyhow::Result<Result<Self, u32>> {
        use std::io::Write as _;
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let path = dir.join(LOCK);
        for _ in 0..3 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    if let Err(e) = writeln!(f, "{}", std::process::id()) {
                        // a full disk: no lock half-made is left behind
                        drop(f);
                        let _ = std::fs::remove_file(&path);
                        return Err(e).with_context(|| format!("writing {}", path.display()));
                    }
                    return Ok(Ok(Self { path }));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder = std::fs::read_to_string(&path)
                        .ok()
                        .and_then(|s| s.trim().parse::<u32>().ok());
                    match holder {
                        Some(pid) if Path::new(&format!("/proc/{pid}")).exists() => {
                            return Ok(Err(pid));
                        }
                        // the holder is gone (killed): its lock is stale
                        _ => {
                            let _ = std::fs::remove_file(&path);
                        }
                    }
                }
                Err(e) => {
                    return Err(e).with_context(|| format!("creating {}", path.display()));
                }
            }
        }
        bail!("could not take the lock {}", path.display())
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}
