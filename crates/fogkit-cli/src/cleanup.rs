//! The temporary outputs (and the directories made for them) alive in this
//! run, so that SIGINT, SIGTERM and SIGHUP remove them before the process
//! ends, and the outputs of a run are renamed into place as a set.
//!
//! Every temporary file and every directory an output creates is entered
//! here while the registry's lock is held, and leaves it when it is renamed
//! into place ([`commit_all`]) or removed (its [`Temp`] is dropped). The
//! signal thread takes the same lock, so a file is either committed or
//! removed, never left half-way. SIGXFSZ (the file-size limit, `ulimit -f`)
//! is caught rather than left to kill the process: the write then fails
//! with "File too large" and the normal error path removes the file.

use crate::error::{CliError, CliResult};
use std::io;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

struct Entry {
    id: u64,
    path: PathBuf,
    /// The final name, as the user gave it (for the interruption message).
    shown: String,
    dir: bool,
}

struct Registry {
    next: u64,
    live: Vec<Entry>,
    command: &'static str,
}

static REG: Mutex<Registry> = Mutex::new(Registry {
    next: 0,
    live: Vec::new(),
    command: "",
});

fn lock() -> MutexGuard<'static, Registry> {
    REG.lock().unwrap_or_else(|e| e.into_inner())
}

impl Registry {
    fn add(&mut self, path: PathBuf, shown: String, dir: bool) -> u64 {
        self.next += 1;
        self.live.push(Entry {
            id: self.next,
            path,
            shown,
            dir,
        });
        self.next
    }

    fn remove(&mut self, id: u64) {
        self.live.retain(|e| e.id != id);
    }
}

/// A registered temporary file: removed (and unregistered) when dropped,
/// unless [`commit_all`] renamed it into place.
pub struct Temp {
    tmp: Option<tempfile::TempPath>,
    id: u64,
}

impl Temp {
    /// The temporary file's path (to draw into or read back).
    pub fn path(&self) -> &Path {
        self.tmp.as_deref().unwrap_or(Path::new(""))
    }
}

impl Drop for Temp {
    fn drop(&mut self) {
        // remove the file first, then forget it: a signal in between only
        // finds a file that is already gone
        drop(self.tmp.take());
        if self.id != 0 {
            lock().remove(self.id);
        }
    }
}

/// The longest file name (bytes) of Linux file systems.
const NAME_MAX: usize = 255;

/// Create a registered temporary file in `dir` for the final name `name`
/// (`.NAME.XXXXXX` + `suffix`, the name shortened so the whole stays
/// within NAME_MAX). `shown` is the target as the user named it.
pub fn temp_in(
    dir: &Path,
    name: &str,
    suffix: &str,
    shown: &str,
) -> io::Result<(std::fs::File, Temp)> {
    let room = NAME_MAX - 1 - 1 - 6 - suffix.len();
    let mut cut = name.len().min(room);
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    let mut reg = lock();
    let f = tempfile::Builder::new()
        .prefix(&format!(".{}.", &name[..cut]))
        .suffix(suffix)
        .permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666))
        .tempfile_in(dir)?;
    let (file, tmp) = f.into_parts();
    let id = reg.add(tmp.to_path_buf(), shown.to_string(), false);
    Ok((file, Temp { tmp: Some(tmp), id }))
}

/// Directories created for this run's outputs: removed (when empty) if the
/// run fails or is interrupted, kept by [`DirGuard::keep`].
pub struct DirGuard {
    ids: Vec<(u64, PathBuf)>,
}

impl DirGuard {
    /// Create `dir` and its missing parents, remembering those it made.
    pub fn create(dir: &Path) -> io::Result<DirGuard> {
        let mut missing = Vec::new();
        let mut p = dir.to_path_buf();
        while !p.as_os_str().is_empty() && std::fs::symlink_metadata(&p).is_err() {
            missing.push(p.clone());
            match p.parent() {
                Some(q) => p = q.to_path_buf(),
                None => break,
            }
        }
        let mut guard = DirGuard { ids: Vec::new() };
        // outermost first, each registered as soon as it exists
        for d in missing.into_iter().rev() {
            let mut reg = lock();
            match std::fs::create_dir(&d) {
                Ok(()) => {}
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(e),
            }
            let id = reg.add(d.clone(), d.display().to_string(), true);
            guard.ids.push((id, d));
        }
        Ok(guard)
    }

    /// The run succeeded: keep the directories.
    pub fn keep(mut self) {
        let mut reg = lock();
        for (id, _) in self.ids.drain(..) {
            reg.remove(id);
        }
    }
}

impl Drop for DirGuard {
    fn drop(&mut self) {
        let mut reg = lock();
        for (id, d) in self.ids.drain(..).rev() {
            let _ = std::fs::remove_dir(&d);
            reg.remove(id);
        }
    }
}

/// An output written completely, waiting to be renamed into place.
pub struct Ready {
    target: PathBuf,
    shown: String,
    what: &'static str,
    temp: Temp,
}

impl Ready {
    /// A finished temporary file `temp` for `target`; `what` names the kind
    /// of output in messages ("output", "figure").
    pub fn new(target: PathBuf, shown: String, what: &'static str, temp: Temp) -> Self {
        Ready {
            target,
            shown,
            what,
            temp,
        }
    }

    /// The final path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The temporary file holding the finished content.
    pub fn temp_path(&self) -> &Path {
        self.temp.path()
    }
}

/// Rename every finished output into place, together: nothing is renamed
/// until every output of the run is complete, and a signal cannot come in
/// between (it waits for the lock).
pub fn commit_all(items: Vec<Ready>) -> CliResult {
    let mut reg = lock();
    let mut first_err = None;
    for mut r in items {
        let Some(tmp) = r.temp.tmp.take() else {
            continue;
        };
        match tmp.persist(&r.target) {
            Ok(()) => reg.remove(r.temp.id),
            Err(e) => {
                let _ = std::fs::remove_file(&e.path);
                reg.remove(r.temp.id);
                first_err.get_or_insert_with(|| {
                    CliError::input(format!(
                        "{}: cannot write {}: {}",
                        r.shown,
                        r.what,
                        crate::output::io_message(&e.error)
                    ))
                });
            }
        }
        // the TempPath was consumed: dropping `r.temp` only unregisters,
        // which needs the lock held here; forget the id first
        r.temp.id = 0;
    }
    drop(reg);
    first_err.map_or(Ok(()), Err)
}

/// Install the handlers: SIGINT, SIGTERM and SIGHUP remove the temporary
/// files, say what was interrupted and exit 128 + the signal number;
/// SIGXFSZ is caught so that an over-long write fails with EFBIG.
pub fn install(command: &'static str) {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGXFSZ};
    lock().command = command;
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let _ = signal_hook::flag::register(SIGXFSZ, flag);
    if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) {
        std::thread::spawn(move || {
            if let Some(sig) = signals.forever().next() {
                interrupted(sig);
            }
        });
    }
}

fn interrupted(sig: i32) -> ! {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let name = match sig {
        SIGINT => "SIGINT",
        SIGTERM => "SIGTERM",
        SIGHUP => "SIGHUP",
        _ => "a signal",
    };
    // hold the lock to the end: no output is committed after this
    let reg = lock();
    let mut unwritten = Vec::new();
    for e in reg.live.iter().filter(|e| !e.dir) {
        let _ = std::fs::remove_file(&e.path);
        unwritten.push(e.shown.clone());
    }
    for e in reg.live.iter().rev().filter(|e| e.dir) {
        let _ = std::fs::remove_dir(&e.path);
    }
    let what = if reg.command.is_empty() {
        "fogkit".to_string()
    } else {
        format!("fogkit {}", reg.command)
    };
    let msg = if unwritten.is_empty() {
        format!("error: {what} interrupted by {name}")
    } else {
        format!(
            "error: {what} interrupted by {name}: not written: {} (temporary files removed)",
            unwritten.join(", ")
        )
    };
    if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        // clear a progress bar's line first
        eprint!("\r\x1b[2K");
    }
    eprintln!("{msg}");
    std::process::exit(128 + sig)
}
