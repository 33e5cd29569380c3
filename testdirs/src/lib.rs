//! Folders for the fixtures that the tests of one test binary share (built once, in a
//! `static`), removed when the process exits.
//!
//! A `tempfile::TempDir` kept in a `static` is never dropped, because statics have no
//! destructors: every run of such a test binary left its fixtures behind in the temporary
//! folder. The release tests alone left 1.7 GB per run, and a few hundred runs filled the disk
//! that CI then ran on. A [`SharedDir`] is removed by an `atexit` handler instead, which runs
//! both when the test harness returns and when it exits with status 101 after a failure.
//!
//! A process killed by a signal runs no handler. Its folder carries its process id in the name
//! (`irispath-test-<pid>-…`), and the next [`SharedDir::new`] removes every such folder whose
//! process is gone. The ids are read in this process's `/proc`, so a temporary folder shared
//! with processes of another PID namespace (another container) must not be used for these;
//! `.ci/run` sets `TMPDIR` inside its clone.

use std::io;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, Once};

/// The start of every shared folder's name, before the process id.
const PREFIX: &str = "irispath-test-";

/// A temporary folder that lives until the process exits.
#[derive(Debug)]
pub struct SharedDir {
    path: PathBuf,
}

/// The folders to remove at exit.
static REGISTERED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

impl SharedDir {
    /// Creates a folder in the system's temporary folder and registers it for removal when the
    /// process exits; first removes the folders that killed test processes left there.
    pub fn new() -> io::Result<SharedDir> {
        SharedDir::new_in(&std::env::temp_dir())
    }

    /// As [`SharedDir::new`], in `base`.
    pub fn new_in(base: &Path) -> io::Result<SharedDir> {
        remove_orphans(base);
        let path = tempfile::Builder::new()
            .prefix(&format!("{PREFIX}{}-", std::process::id()))
            .tempdir_in(base)?
            .keep();
        register(path.clone());
        Ok(SharedDir { path })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

fn register(path: PathBuf) {
    static HANDLER: Once = Once::new();
    HANDLER.call_once(|| {
        #[cfg(unix)]
        // SAFETY: `remove_registered` is an `extern "C" fn()` that does not unwind.
        unsafe {
            libc::atexit(remove_registered);
        }
    });
    REGISTERED
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(path);
}

/// Removes every registered folder. Runs at exit: it must not panic.
extern "C" fn remove_registered() {
    let paths = std::mem::take(&mut *REGISTERED.lock().unwrap_or_else(|e| e.into_inner()));
    for p in paths {
        let _ = std::fs::remove_dir_all(p);
    }
}

/// Removes the shared folders under `base` whose process no longer runs (killed by a signal, so
/// its handler never ran). Only where `/proc` tells which processes run.
fn remove_orphans(base: &Path) {
    let proc_fs = Path::new("/proc/self");
    if !proc_fs.exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(base) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = owner_pid(&name.to_string_lossy()) else {
            continue;
        };
        if pid != std::process::id() && !Path::new("/proc").join(pid.to_string()).exists() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

/// The process id in a shared folder's name, `None` for any other name.
fn owner_pid(name: &str) -> Option<u32> {
    let rest = name.strip_prefix(PREFIX)?;
    let (pid, _) = rest.split_once('-')?;
    pid.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_owner_is_read_from_shared_names_only() {
        assert_eq!(owner_pid("irispath-test-4242-Ab12Cd"), Some(4242));
        assert_eq!(owner_pid("irispath-test-x-Ab12Cd"), None);
        assert_eq!(owner_pid(".tmpAb12Cd"), None);
        assert_eq!(owner_pid("irispath-test-4242"), None);
    }
}
