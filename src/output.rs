//! Writing output files safely: every file is written under a temporary name in the same
//! folder and renamed over the target only when it is complete, so a failure never leaves a
//! half-written file behind — not even when the process is interrupted: the binary calls
//! [`remove_temporaries_on_interrupt`], whose signal handler (SIGINT, SIGTERM, SIGHUP)
//! removes the temporary files being written and then lets the signal end the process as it
//! would have.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicPtr, Ordering};

/// The temporary name used while `path` is being written: a hidden sibling with the
/// process id, so two processes writing the same target do not collide.
fn temporary_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".to_string());
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// The temporary files being written now, for the signal handler: a fixed table, because a
/// handler may neither lock nor allocate. Whoever swaps a slot's pointer out owns it (the
/// writer frees it, the handler only unlinks and never returns to the program).
const PENDING_SLOTS: usize = 64;
static PENDING: [AtomicPtr<std::ffi::c_char>; PENDING_SLOTS] =
    [const { AtomicPtr::new(std::ptr::null_mut()) }; PENDING_SLOTS];

/// A temporary file listed in [`PENDING`] while it lives; unlisted on drop.
struct Pending(Option<usize>);

impl Pending {
    /// Lists `tmp` (before it is created). With every slot taken (64 files written at
    /// once), the file is written unlisted: an interrupt could then leave it behind.
    fn new(tmp: &Path) -> Pending {
        #[cfg(unix)]
        {
            use std::os::unix::ffi::OsStrExt;
            let Ok(c) = std::ffi::CString::new(tmp.as_os_str().as_bytes()) else {
                return Pending(None);
            };
            let raw = c.into_raw();
            for (i, slot) in PENDING.iter().enumerate() {
                if slot
                    .compare_exchange(
                        std::ptr::null_mut(),
                        raw,
                        Ordering::SeqCst,
                        Ordering::SeqCst,
                    )
                    .is_ok()
                {
                    return Pending(Some(i));
                }
            }
            // SAFETY: `raw` came from `CString::into_raw` just above and was never shared.
            drop(unsafe { std::ffi::CString::from_raw(raw) });
        }
        #[cfg(not(unix))]
        let _ = tmp;
        Pending(None)
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        if let Some(i) = self.0 {
            let raw = PENDING[i].swap(std::ptr::null_mut(), Ordering::SeqCst);
            if !raw.is_null() {
                // SAFETY: every non-null slot holds a pointer from `CString::into_raw`, and
                // the swap made this the only owner.
                drop(unsafe { std::ffi::CString::from_raw(raw) });
            }
        }
    }
}

/// The signal handler: unlink every listed temporary file, then end the process by the
/// same signal with its default action (the exit status a shell expects). Only
/// async-signal-safe calls: atomic swaps, `unlink`, `signal`, `raise`.
#[cfg(unix)]
extern "C" fn remove_temporaries_and_reraise(sig: libc::c_int) {
    for slot in &PENDING {
        let raw = slot.swap(std::ptr::null_mut(), Ordering::SeqCst);
        if !raw.is_null() {
            // SAFETY: a NUL-terminated path from `CString::into_raw`; never freed by the
            // writer once swapped out here.
            unsafe {
                libc::unlink(raw);
            }
        }
    }
    // SAFETY: both are async-signal-safe; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(sig, libc::SIG_DFL);
        libc::raise(sig);
    }
}

/// Installs the handler that removes the temporary files of [`write_atomic`] when SIGINT,
/// SIGTERM or SIGHUP ends the process (then the signal's default action ends it as
/// before; a signal inherited as ignored stays ignored). Call once, early in `main`. A no-op off Unix. What remains possible: a
/// temporary whose `create` runs on another thread in the microseconds between the
/// handler's unlink and the process's end; SIGKILL, which no handler sees.
pub fn remove_temporaries_on_interrupt() {
    #[cfg(unix)]
    for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
        // SAFETY: the handler only makes async-signal-safe calls (see above). A signal the
        // parent set to be ignored (`nohup`, a background job of a script) stays ignored.
        unsafe {
            let previous = libc::signal(
                sig,
                remove_temporaries_and_reraise as extern "C" fn(libc::c_int) as libc::sighandler_t,
            );
            if previous == libc::SIG_IGN {
                libc::signal(sig, libc::SIG_IGN);
            }
        }
    }
}

/// Writes `path` atomically: `fill` writes the content into a buffered writer on a temporary
/// file, which is flushed, synced and renamed over `path` only when `fill` succeeds. On any
/// error the temporary file is removed and `path` is left as it was.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> Result<()>,
{
    let tmp = temporary_name(path);
    let _pending = Pending::new(&tmp);
    let result = (|| {
        let file = File::create(&tmp).map_err(|e| Error::write(path, e))?;
        let mut w = BufWriter::new(file);
        fill(&mut w)?;
        w.flush().map_err(|e| Error::write(path, e))?;
        let file = w
            .into_inner()
            .map_err(|e| Error::write(path, e.into_error()))?;
        file.sync_all().map_err(|e| Error::write(path, e))?;
        std::fs::rename(&tmp, path).map_err(|e| Error::write(path, e))
    })();
    if result.is_err() {
        // Best effort: the temporary may not exist if creating it was what failed.
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Maps an I/O error raised while filling a file to an [`Error::Io`] naming `path`.
pub fn io_err(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| Error::write(path, e)
}

/// Writes `value` as pretty-printed JSON to `path`, atomically (the stats files of `docs/CLI.md`).
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let json = serde_json::to_string_pretty(value)
        .map_err(|e| Error::Option(format!("{}: cannot encode JSON: {e}", path.display())))?;
    write_atomic(path, |w| writeln!(w, "{json}").map_err(io_err(path)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_write_leaves_nothing_behind() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.txt");
        let r = write_atomic(&target, |w| {
            w.write_all(b"partial").map_err(io_err(&target))?;
            Err(Error::Option("stop".into()))
        });
        assert!(r.is_err());
        assert!(!target.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn completed_write_replaces_target() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.txt");
        std::fs::write(&target, "old").unwrap();
        write_atomic(&target, |w| w.write_all(b"new").map_err(io_err(&target))).unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
