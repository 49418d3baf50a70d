//! The exclusive advisory lock of a run file: `RUN.mcap.lock` beside it, held by the process
//! running, resuming or merging into the run and holding that process's id. The kernel
//! releases the lock on any death of its holder (a stale lock file is simply locked again); a
//! clean exit removes the file. Whether a run is live is decided by the lock itself, never by
//! the pid in the file alone: a killed holder's pid may belong to another process by now.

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
        // a reader's probe ([`live_holder`]) holds a shared lock for a moment: look again
        // for up to 0.2 s before calling the lock held
        let mut attempt = 0;
        let locked = loop {
            match file.try_lock() {
                Err(TryLockError::WouldBlock) if attempt < 20 => {
                    attempt += 1;
                    std::thread::sleep(std::time::Duration::from_millis(10));
                }
                r => break r,
            }
        };
        match locked {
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

/// Who holds the lock of a run file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Holder {
    /// Nobody: no lock file, or its holder is gone (the kernel released the lock).
    Nobody,
    /// A live process holds it; its pid as the lock file names it (None while not yet
    /// written).
    Live(Option<u32>),
}

/// Who holds the lock of `run`, decided by the lock: a shared lock tried for a moment (and
/// dropped at once) succeeds only if no run, resume or merge holds it. The pid is then read
/// from the file, for messages. For readers such as `granular watch` and `report`; the
/// writers retry for 0.2 s, so a probe never makes them fail.
pub fn holder(run: &Path) -> Holder {
    let path = lock_path(run);
    let Ok(mut file) = File::open(&path) else {
        return Holder::Nobody;
    };
    match file.try_lock_shared() {
        Ok(()) => {
            let _ = file.unlock();
            Holder::Nobody
        }
        Err(_) => {
            let mut s = String::new();
            let _ = file.read_to_string(&mut s);
            Holder::Live(s.trim().parse().ok())
        }
    }
}

/// The pid of the live holder of `run`'s lock ([`holder`]), if any (0 if it has not written
/// its pid yet).
pub fn live_holder(run: &Path) -> Option<u32> {
    match holder(run) {
        Holder::Nobody => None,
        Holder::Live(pid) => Some(pid.unwrap_or(0)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn liveness_is_the_locks_not_the_pid_in_the_file() {
        let dir = std::env::temp_dir().join(format!("granular-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let run = dir.join("r.mcap");
        assert_eq!(holder(&run), Holder::Nobody);
        // a leftover lock file naming a live process (this one: as a reused pid would)
        std::fs::write(lock_path(&run), format!("{}\n", std::process::id())).unwrap();
        assert_eq!(holder(&run), Holder::Nobody, "a pid alone is not a holder");
        let lock = RunLock::acquire(&run).unwrap();
        assert_eq!(holder(&run), Holder::Live(Some(std::process::id())));
        // a probe does not make the writer's own second try fail for long: a second
        // acquire is refused because the lock is held, naming the holder
        match RunLock::acquire(&run) {
            Err(LockError::Held { holder, .. }) => {
                assert_eq!(holder, std::process::id().to_string())
            }
            other => panic!("{other:?}"),
        }
        drop(lock);
        assert_eq!(holder(&run), Holder::Nobody);
        assert!(!lock_path(&run).exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
