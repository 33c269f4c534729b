//! The temporary outputs (and the directories made for them) alive in this
//! run, so that SIGINT, SIGTERM and SIGHUP remove them before the process
//! ends, and the outputs of a run are renamed into place as a set.
//!
//! Every temporary file and every directory an output creates is entered
//! here while the registry's lock is held, and leaves it when it is renamed
//! into place ([`commit_all`]) or removed (its [`Temp`] is dropped). The
//! signal thread takes the same lock, so a file is either committed or
//! removed, never left half-way. A command that reads until it is told to
//! stop (`compensate --follow`, `record`) arms [`stop_on_signal`]: the
//! first signal then sets its [`Stop`] and the command ends normally.
//! SIGXFSZ (the file-size limit, `ulimit -f`) is caught rather than left
//! to kill the process: the write then fails
//! with "File too large" and the normal error path removes the file.

use crate::error::{CliError, CliResult};
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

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

/// Create (or truncate) `path` itself as a registered output: written in
/// place while the run goes on (`compensate --follow`: `tail -f` shows the
/// rows), removed like a temporary file if the run fails or is aborted;
/// [`commit_all`] keeps it (the rename into place is to itself). `shown`
/// is the target as the user named it.
pub fn live_at(path: &Path, shown: &str) -> io::Result<(std::fs::File, Temp)> {
    let tmp = tempfile::TempPath::try_from_path(path)?;
    let mut reg = lock();
    let file = match std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .open(path)
    {
        Ok(f) => f,
        Err(e) => {
            // not ours to remove: it may be someone's file we cannot write
            let _ = tmp.keep();
            return Err(e);
        }
    };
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
/// files, say what was interrupted and exit 128 + the signal number —
/// unless the command asked to be stopped instead ([`stop_on_signal`]);
/// SIGXFSZ is caught so that an over-long write fails with EFBIG.
pub fn install(command: &'static str) {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGXFSZ};
    lock().command = command;
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let _ = signal_hook::flag::register(SIGXFSZ, flag);
    if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) {
        std::thread::spawn(move || {
            for sig in signals.forever() {
                let armed = STOP.lock().unwrap_or_else(|e| e.into_inner()).clone();
                match armed {
                    // the first signal of a stoppable command: a normal end
                    Some((stop, quiet)) if stop.signal.load(Ordering::SeqCst) == 0 => {
                        stop.signal.store(sig, Ordering::SeqCst);
                        stop.set.store(true, Ordering::SeqCst);
                        if !quiet {
                            let reg = lock();
                            let what = if reg.command.is_empty() {
                                "fogkit".to_string()
                            } else {
                                format!("fogkit {}", reg.command)
                            };
                            drop(reg);
                            eprintln!(
                                "note: {what}: {}: stopping, finishing the outputs ({} again aborts without them)",
                                signal_name(sig),
                                signal_name(sig)
                            );
                        }
                    }
                    _ => interrupted(sig),
                }
            }
        });
    }
}

/// The stop request of a stoppable command, armed by [`stop_on_signal`].
static STOP: Mutex<Option<(Arc<StopState>, bool)>> = Mutex::new(None);

#[derive(Debug, Default)]
struct StopState {
    set: AtomicBool,
    /// The signal that asked (0: none yet).
    signal: AtomicI32,
}

/// A request to stop: set by the first SIGINT, SIGTERM or SIGHUP once
/// [`stop_on_signal`] has armed it, or by the command itself
/// ([`Stop::request`], e.g. at the end of `--duration`, or when its
/// deadline passes). Cheap to clone and to poll (one atomic load; with a
/// deadline, a clock read).
#[derive(Debug, Clone)]
pub struct Stop {
    state: Arc<StopState>,
    deadline: Option<Instant>,
}

impl Stop {
    /// A request that only the command sets (not armed for signals).
    pub fn new() -> Self {
        Stop {
            state: Arc::default(),
            deadline: None,
        }
    }

    /// The same request, also set once `after` has passed from now
    /// (`--duration S`).
    pub fn with_deadline(mut self, after: Option<Duration>) -> Self {
        self.deadline = after.map(|d| Instant::now() + d);
        self
    }

    /// Ask to stop.
    pub fn request(&self) {
        self.state.set.store(true, Ordering::SeqCst);
    }

    /// Whether a stop was asked for (by a signal, by [`Stop::request`], or
    /// by the deadline passing, which sets it).
    pub fn is_set(&self) -> bool {
        if self.state.set.load(Ordering::Relaxed) {
            return true;
        }
        if self.deadline.is_some_and(|d| Instant::now() >= d) {
            self.request();
            return true;
        }
        false
    }

    /// The name of the signal that asked to stop (`SIGINT`, …), if one did.
    pub fn signal(&self) -> Option<&'static str> {
        match self.state.signal.load(Ordering::SeqCst) {
            0 => None,
            s => Some(signal_name(s)),
        }
    }

    /// Sleep for at most `d`, waking early (within about 10 ms) when a
    /// stop is asked for; whether it is.
    pub fn sleep(&self, d: Duration) -> bool {
        let end = Instant::now() + d;
        loop {
            if self.is_set() {
                return true;
            }
            let now = Instant::now();
            if now >= end {
                return false;
            }
            std::thread::sleep((end - now).min(Duration::from_millis(10)));
        }
    }
}

impl Default for Stop {
    fn default() -> Self {
        Stop::new()
    }
}

/// Make SIGINT, SIGTERM and SIGHUP a normal end of this command: from now
/// on the first of them sets the returned [`Stop`] (and, unless `quiet`,
/// says so on standard error) instead of removing the temporary outputs
/// and exiting; a second one still aborts as [`install`] describes (exit
/// 128 + the signal number, no outputs). A signal before this call aborts.
///
/// The signal handler only sets a flag: the command must notice it, so
/// nothing it waits on may block for long. `compensate --follow` reads its
/// input on a thread of its own and waits for it on a channel with a
/// timeout ([`crate::follow`]), checking [`Stop::is_set`] between waits;
/// a read blocked on a silent pipe or serial port is then simply left
/// behind (the process exits with it).
///
/// `fogkit record` (a serial port until Ctrl-C or `--duration`) calls
/// `let stop = cleanup::stop_on_signal(quiet).with_deadline(duration)`
/// once the port is open and the outputs created, reads the port on its
/// own thread with the port's read timeout and `stop.is_set()` between
/// reads (at a stop it first takes what the kernel holds, so no frame
/// already received is lost), decodes on the main thread what arrives,
/// and at the end finishes the decoder (its truncated tail counted),
/// writes STATS.json, commits the outputs and returns `Ok` (exit 0).
/// [`Stop::signal`] names the signal for the closing message.
pub fn stop_on_signal(quiet: bool) -> Stop {
    let stop = Stop::new();
    *STOP.lock().unwrap_or_else(|e| e.into_inner()) = Some((stop.state.clone(), quiet));
    stop
}

fn signal_name(sig: i32) -> &'static str {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    match sig {
        SIGINT => "SIGINT",
        SIGTERM => "SIGTERM",
        SIGHUP => "SIGHUP",
        _ => "a signal",
    }
}

fn interrupted(sig: i32) -> ! {
    let name = signal_name(sig);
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
