//! The exclusive advisory lock of a run file: `RUN.mcap.lock` beside it, held by the process
//! running or resuming the run and holding that process's id. The kernel releases the lock on
//! any death of its holder (a stale lock file is simply locked again); a clean exit removes the
//! file.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Why a run's lock could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another live process holds it.
    #[error(
        "{} is in use by process {holder} (a run or resume of it is still going; \
         wait for it to end or stop it first; lock file {})",
        run.display(),
        lock.display()
    )]
    Held {
        /// The run file.
        run: PathBuf,
        /// The lock file.
        lock: PathBuf,
        /// The holder's pid as the lock file states it (or, if it wrote none within 0.5 s, a
        /// phrase saying so).
        holder: String,
    },
    /// The lock file could not be opened, locked or written.
    #[error("locking {}: {source}", lock.display())]
    Io {
        /// The lock file.
        lock: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// A held lock of a run file; dropping it removes the lock file and releases the lock.
#[derive(Debug)]
pub struct RunLock {
    file: File,
    path: PathBuf,
}

/// The lock file of run file `run`.
pub fn lock_path(run: &Path) -> PathBuf {
    PathBuf::from(format!("{}.lock", run.display()))
}

impl RunLock {
    /// Takes the exclusive lock of `run` without waiting, writing this process's id into it.
    pub fn acquire(run: &Path) -> Result<RunLock, LockError> {
        let path = lock_path(run);
        let io = |source| LockError::Io {
            lock: path.clone(),
            source,
        };
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(io)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                // the holder writes its pid right after it takes the lock: a process that
                // took it a moment ago may not have yet, so look again for up to 0.5 s
                let mut holder = String::new();
                for _ in 0..50 {
                    let mut s = String::new();
                    let _ = file.seek(SeekFrom::Start(0));
                    let _ = file.read_to_string(&mut s);
                    if !s.trim().is_empty() {
                        holder = s.trim().to_string();
                        break;
                    }
                    std::thread::sleep(std::time::Duration::from_millis(10));
                }
                if holder.is_empty() {
                    holder = "(its pid not yet written)".to_string();
                }
                return Err(LockError::Held {
                    run: run.to_owned(),
                    lock: path,
                    holder,
                });
            }
            Err(TryLockError::Error(e)) => return Err(io(e)),
        }
        file.set_len(0).map_err(io)?;
        file.seek(SeekFrom::Start(0)).map_err(io)?;
        writeln!(file, "{}", std::process::id()).map_err(io)?;
        file.flush().map_err(io)?;
        Ok(RunLock { file, path })
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        // removed while still held, so no other process sees it unlocked and then loses it
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

/// The process that holds the lock of `run`, without taking it: the pid its lock file names,
/// if that process is alive (`/proc/<pid>` exists and is not a zombie). `None`: no lock file,
/// no pid in it, or its holder is gone (killed: the kernel released the lock, the file stayed).
/// For readers such as `granular watch`, which must never take the lock (a `resume` taking it
/// at that moment would be refused).
pub fn live_holder(run: &Path) -> Option<u32> {
    let text = std::fs::read_to_string(lock_path(run)).ok()?;
    let pid: u32 = text.trim().parse().ok()?;
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // the state follows the command name in parentheses
    let state = stat.get(stat.rfind(')')? + 2..)?.chars().next()?;
    (state != 'Z' && state != 'X').then_some(pid)
}
