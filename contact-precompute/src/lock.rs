//! One writer per output file: an advisory lock on `OUT.lock`, held by a sweep (with its
//! checkpoint `OUT.partial`) or a merge for as long as it runs.
//!
//! The lock is the operating system's advisory file lock (`flock` on Unix) on `OUT.lock`, taken
//! without waiting: a second sweep or merge to the same `--out` stops at once with an error
//! that names the process holding it, before it computes or writes anything. The lock file
//! holds the holder's process id and command line, for that message. The kernel releases the
//! lock when its holder exits, even after a `kill -9`; a lock file left behind by a killed
//! process is then taken over by the next run.
//!
//! The holder removes the lock file when it is done, while still holding the lock. A process
//! that opened the file just before it was removed finds, once it holds the lock, that the path
//! no longer names the file it locked, and starts again; so two processes never both believe
//! they hold the lock.

use crate::error::ContactError;
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// Path of the lock file that guards the output `out`.
pub fn lock_path(out: &Path) -> PathBuf {
    let mut name = out.as_os_str().to_owned();
    name.push(".lock");
    PathBuf::from(name)
}

/// Path of the checkpoint that belongs to the table `out`.
pub fn checkpoint_path(out: &Path) -> PathBuf {
    let mut name = out.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
}

/// A held lock on an output file; released (and its lock file removed) on drop.
#[derive(Debug)]
pub struct OutputLock {
    file: File,
    path: PathBuf,
}

impl OutputLock {
    /// Take the lock of `out` for `what` (e.g. "sweep"), or fail at once naming the process
    /// that holds it.
    pub fn acquire(out: &Path, what: &str) -> Result<Self, ContactError> {
        let path = lock_path(out);
        for _ in 0..100 {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|e| ContactError::io("creating the lock file", &path, e))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    // The holder writes its note just after taking the lock: give it a moment.
                    let mut holder = String::new();
                    for _ in 0..10 {
                        holder.clear();
                        let _ = file.rewind();
                        let _ = file.read_to_string(&mut holder);
                        if !holder.trim().is_empty() {
                            break;
                        }
                        std::thread::sleep(std::time::Duration::from_millis(10));
                    }
                    let holder = holder.trim();
                    let holder = if holder.is_empty() {
                        "another process".to_string()
                    } else {
                        format!("another process ({holder})")
                    };
                    return Err(ContactError::invalid(
                        "--out",
                        format!(
                            "{} is being written by {holder}, which holds {}; wait for it to \
                             finish, or choose another --out",
                            out.display(),
                            path.display()
                        ),
                    ));
                }
                Err(TryLockError::Error(e)) => {
                    return Err(ContactError::io("locking", &path, e));
                }
            }
            if !still_names(&path, &file) {
                // Removed (and perhaps re-created) by the previous holder in the meantime.
                continue;
            }
            let note = format!(
                "pid {}: contact-precompute {what}, {}",
                std::process::id(),
                command_line()
            );
            let _ = file.set_len(0);
            let _ = file.rewind();
            let _ = file.write_all(note.as_bytes());
            let _ = file.flush();
            // Temporary files that a killed writer of this output left behind.
            tables::codec::remove_stale_temporaries(out);
            tables::codec::remove_stale_temporaries(&checkpoint_path(out));
            return Ok(OutputLock { file, path });
        }
        Err(ContactError::invalid(
            "--out",
            format!(
                "could not take the lock {}: other processes keep replacing it",
                path.display()
            ),
        ))
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Remove the file while the lock is still held, then release it (see the module docs).
        if still_names(&self.path, &self.file) {
            let _ = std::fs::remove_file(&self.path);
        }
        let _ = self.file.unlock();
    }
}

/// Whether `path` still names the open file `file` (the same inode on Unix).
fn still_names(path: &Path, file: &File) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (std::fs::metadata(path), file.metadata()) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = file;
        path.exists()
    }
}

/// The command line, for the lock file.
fn command_line() -> String {
    std::env::args_os()
        .map(|a| a.to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_of_the_same_output_is_refused_naming_the_holder() {
        let dir = tables::test_support::TempDir::new("cp-lock");
        let out = dir.path().join("t.rmct");
        let first = OutputLock::acquire(&out, "sweep").unwrap();
        assert!(lock_path(&out).exists());
        let e = OutputLock::acquire(&out, "merge").unwrap_err().to_string();
        assert!(
            e.contains("--out") && e.contains(&format!("pid {}", std::process::id())),
            "{e}"
        );
        drop(first);
        assert!(!lock_path(&out).exists(), "the lock file is removed");
        let again = OutputLock::acquire(&out, "sweep").unwrap();
        drop(again);
    }
}
