//! Atomic outputs: written to a temporary file beside the target and
//! renamed on success, so a failed run leaves no partial file (CLI.md).
//! The outputs of a run are renamed together at its end ([`Pending`]):
//! until every one is complete, none is in place.
//!
//! A symlink is followed (the file it points to is replaced, the link
//! stays). A target that exists and is not a regular file (a FIFO, a
//! device such as `/dev/null`) is written directly: it cannot be replaced,
//! and renaming over it would destroy it. A path that names an open file
//! descriptor (`/dev/stdout`, `/dev/stderr`, `/dev/fd/N`,
//! `/proc/self/fd/N`, or a symlink to one) is written through that
//! descriptor in place, whatever it is open on: `-o /dev/stdout >> log`
//! appends to `log` exactly as `-o -` does. An existing file keeps its
//! permissions (and, where allowed, its owner); a read-only one is refused.
//!
//! Standard output closed by its reader (`| head`): a command with no other
//! output stops quietly with success; a command with side outputs
//! ([`Output::keep_going_if_closed`]) discards the rest of that stream and
//! finishes the side outputs, succeeding only if they are all written.

use crate::cleanup::{self, DirGuard, Ready, Temp};
use crate::error::{CliError, CliResult};
use std::fs;
use std::io::{self, BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

/// An output being written: a file (atomically), a special file, or an
/// open descriptor (standard output).
pub struct Output {
    target: Target,
    shown: String,
    what: &'static str,
}

enum Target {
    Stream {
        w: BufWriter<Box<dyn Write + Send>>,
        closed: bool,
        keep_going: bool,
    },
    Direct(BufWriter<fs::File>),
    File {
        path: PathBuf,
        w: BufWriter<fs::File>,
        temp: Temp,
    },
}

/// The message of an I/O error without the temporary path tempfile adds.
pub fn io_message(e: &io::Error) -> String {
    if let Some(code) = e.raw_os_error() {
        return io::Error::from_raw_os_error(code).to_string();
    }
    // tempfile wraps the OS error with ` at path "<its temporary path>"`
    let s = e.to_string();
    match s.split_once(" at path \"") {
        Some((head, _)) => head.to_string(),
        None => s,
    }
}

/// The parent directory of `path` (`.` for a bare file name).
pub fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Where to write `path`: a symlink's target, else the path itself.
fn resolve(path: &Path) -> PathBuf {
    match fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => fs::canonicalize(path).unwrap_or_else(|_| {
            // a dangling link: write where it points
            fs::read_link(path)
                .map(|t| parent_dir(path).join(t))
                .unwrap_or_else(|_| path.to_path_buf())
        }),
        _ => path.to_path_buf(),
    }
}

/// The descriptor `path` names, if it is one of this process's open
/// descriptors: `/dev/stdout` (a link to `/proc/self/fd/1`), `/dev/fd/N`,
/// `/proc/self/fd/N`, or a chain of symlinks ending at one.
fn fd_target(path: &Path) -> Option<u32> {
    let own = PathBuf::from(format!("/proc/{}", std::process::id()));
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        let n = p.file_name().and_then(|n| n.to_str()?.parse::<u32>().ok());
        if let Some(n) = n {
            let dir = fs::canonicalize(parent_dir(&p)).ok()?;
            // /proc/PID/fd, or /proc/PID/task/TID/fd (thread-self)
            if dir.starts_with(&own) && dir.file_name().is_some_and(|f| f == "fd") {
                return Some(n);
            }
        }
        match fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let t = fs::read_link(&p).ok()?;
                p = parent_dir(&p).join(t);
            }
            _ => return None,
        }
    }
    None
}

/// A writer on open descriptor `n`, without truncating what it is open on:
/// standard output and error themselves; another descriptor reopened
/// through `/proc/self/fd/N` in append mode when it is open for appending,
/// else at its current offset.
fn open_fd(n: u32) -> io::Result<Box<dyn Write + Send>> {
    match n {
        1 => return Ok(Box::new(io::stdout())),
        2 => return Ok(Box::new(io::stderr())),
        _ => {}
    }
    let info = fs::read_to_string(format!("/proc/self/fdinfo/{n}"))?;
    let field = |k: &str| info.lines().find_map(|l| l.strip_prefix(k)).map(str::trim);
    let flags = field("flags:")
        .and_then(|f| u32::from_str_radix(f, 8).ok())
        .unwrap_or(0);
    let pos = field("pos:")
        .and_then(|p| p.parse::<u64>().ok())
        .unwrap_or(0);
    if flags & 0o3 == 0 {
        // O_RDONLY: not open for writing
        return Err(io::Error::from_raw_os_error(9));
    }
    let path = format!("/proc/self/fd/{n}");
    if flags & 0o2000 != 0 {
        return Ok(Box::new(fs::OpenOptions::new().append(true).open(path)?));
    }
    let mut f = fs::OpenOptions::new().write(true).open(path)?;
    if f.metadata()?.is_file() {
        f.seek(io::SeekFrom::Start(pos))?;
    }
    Ok(Box::new(f))
}

impl Output {
    /// Open `path` for writing (`-` is standard output). The temporary file
    /// is created now, so an unwritable path fails before any work is done.
    pub fn create(path: &Path) -> CliResult<Self> {
        Self::create_as(path, "output")
    }

    /// [`Output::create`], naming the output `what` ("output", "figure")
    /// in messages.
    pub fn create_as(path: &Path, what: &'static str) -> CliResult<Self> {
        Self::open(path, what, false)
    }

    /// [`Output::create`] for an output that is read while it is written
    /// (`compensate --follow`): a regular file is written in place, not
    /// through a temporary file, so that `tail -f` shows what is
    /// [flushed](Output::flush); it is still removed if the run fails or
    /// is aborted, and an existing file is replaced at once (its mode
    /// kept), not at the end.
    pub fn create_live(path: &Path) -> CliResult<Self> {
        Self::open(path, "output", true)
    }

    fn open(path: &Path, what: &'static str, live: bool) -> CliResult<Self> {
        let shown = path.display().to_string();
        let fail = |e: &io::Error| {
            CliError::input(format!("{shown}: cannot write {what}: {}", io_message(e)))
        };
        let stream = |w: Box<dyn Write + Send>, shown: String| Output {
            target: Target::Stream {
                w: BufWriter::with_capacity(1 << 16, w),
                closed: false,
                keep_going: false,
            },
            shown,
            what,
        };
        if path.as_os_str() == "-" {
            return Ok(stream(Box::new(io::stdout()), "standard output".into()));
        }
        if let Some(n) = fd_target(path) {
            let w = open_fd(n).map_err(|e| fail(&e))?;
            return Ok(stream(w, shown));
        }
        let real = resolve(path);
        let mut keep_mode = None;
        if let Ok(m) = fs::metadata(&real) {
            if m.is_dir() {
                return Err(CliError::input(format!(
                    "{shown}: cannot write {what}: is a directory"
                )));
            }
            if !m.is_file() {
                let f = fs::OpenOptions::new()
                    .write(true)
                    .open(&real)
                    .map_err(|e| fail(&e))?;
                return Ok(Output {
                    target: Target::Direct(BufWriter::with_capacity(1 << 16, f)),
                    shown,
                    what,
                });
            }
            if m.permissions().readonly() {
                return Err(CliError::input(format!(
                    "{shown}: cannot write {what}: the file is read-only (make it writable, e.g. chmod u+w, or remove it, to replace it)"
                )));
            }
            keep_mode = Some(m);
        }
        if live {
            let (file, temp) = cleanup::live_at(&real, &shown).map_err(|e| fail(&e))?;
            return Ok(Output {
                target: Target::File {
                    path: real,
                    w: BufWriter::with_capacity(1 << 16, file),
                    temp,
                },
                shown,
                what,
            });
        }
        let name = real
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let (file, temp) =
            cleanup::temp_in(&parent_dir(&real), &name, ".tmp", &shown).map_err(|e| fail(&e))?;
        if let Some(m) = keep_mode {
            // the replaced file's owner where allowed (root), then its
            // mode, not the umask's (a chown may clear set-id bits)
            use std::os::unix::fs::MetadataExt;
            let _ = std::os::unix::fs::fchown(&file, Some(m.uid()), Some(m.gid()));
            file.set_permissions(m.permissions())
                .map_err(|e| fail(&e))?;
        }
        Ok(Output {
            target: Target::File {
                path: real,
                w: BufWriter::with_capacity(1 << 16, file),
                temp,
            },
            shown,
            what,
        })
    }

    /// This command has side outputs: if the reader closes standard output,
    /// discard the rest of it and go on, so the side outputs are finished.
    pub fn keep_going_if_closed(&mut self) {
        if let Target::Stream { keep_going, .. } = &mut self.target {
            *keep_going = true;
        }
    }

    /// Write bytes. A closed standard output (e.g. `| head`) ends the
    /// command quietly with success, or is ignored after
    /// [`Output::keep_going_if_closed`].
    pub fn write_all(&mut self, buf: &[u8]) -> CliResult {
        let r = match &mut self.target {
            Target::Stream {
                closed: true,
                keep_going,
                ..
            } => {
                return if *keep_going {
                    Ok(())
                } else {
                    Err(CliError::closed_pipe())
                }
            }
            Target::Stream {
                w,
                closed,
                keep_going,
            } => match w.write_all(buf) {
                Err(e) if e.kind() == io::ErrorKind::BrokenPipe => {
                    *closed = true;
                    return if *keep_going {
                        Ok(())
                    } else {
                        Err(CliError::closed_pipe())
                    };
                }
                r => r,
            },
            Target::Direct(w) => w.write_all(buf),
            Target::File { w, .. } => w.write_all(buf),
        };
        r.map_err(|e| {
            CliError::input(format!(
                "{}: cannot write {}: {}",
                self.shown,
                self.what,
                io_message(&e)
            ))
        })
    }

    /// Hand what is buffered to the file or stream now (a live output's
    /// reader sees it). A closed standard output is treated as in
    /// [`Output::write_all`].
    pub fn flush(&mut self) -> CliResult {
        let r = match &mut self.target {
            Target::Stream { closed: true, .. } => return Ok(()),
            Target::Stream {
                w,
                closed,
                keep_going,
            } => match w.flush() {
                Err(e) if e.kind() == io::ErrorKind::BrokenPipe => {
                    *closed = true;
                    return if *keep_going {
                        Ok(())
                    } else {
                        Err(CliError::closed_pipe())
                    };
                }
                r => r,
            },
            Target::Direct(w) => w.flush(),
            Target::File { w, .. } => w.flush(),
        };
        r.map_err(|e| {
            CliError::input(format!(
                "{}: cannot write {}: {}",
                self.shown,
                self.what,
                io_message(&e)
            ))
        })
    }

    /// Flush everything; a file is then ready to be renamed into place.
    pub fn finish(self) -> CliResult<Pending> {
        let shown = self.shown;
        let what = self.what;
        let fail = |e: &io::Error| {
            CliError::input(format!("{shown}: cannot write {what}: {}", io_message(e)))
        };
        match self.target {
            Target::Stream { closed: true, .. } => Ok(Pending::default()),
            Target::Stream { mut w, .. } => match w.flush() {
                Ok(()) => Ok(Pending::default()),
                Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(Pending::default()),
                Err(e) => Err(fail(&e)),
            },
            Target::Direct(mut w) => w.flush().map(|()| Pending::default()).map_err(|e| fail(&e)),
            Target::File { path, w, temp } => {
                let f = w.into_inner().map_err(|e| fail(e.error()))?;
                drop(f);
                Ok(Pending {
                    ready: vec![Ready::new(path, shown, what, temp)],
                    dirs: Vec::new(),
                })
            }
        }
    }
}

/// The finished outputs of a run (and the directories made for them),
/// renamed into place together by [`Pending::commit`]; dropped, they are
/// removed.
#[derive(Default)]
pub struct Pending {
    ready: Vec<Ready>,
    dirs: Vec<DirGuard>,
}

impl Pending {
    /// Add another set.
    pub fn add(&mut self, other: Pending) {
        self.ready.extend(other.ready);
        self.dirs.extend(other.dirs);
    }

    /// Finish `out` and add it.
    pub fn finish(&mut self, out: Output) -> CliResult {
        self.add(out.finish()?);
        Ok(())
    }

    /// Keep the directories `g` made if the set is committed.
    pub fn add_dirs(&mut self, g: DirGuard) {
        self.dirs.push(g);
    }

    /// Where the finished content of `target` is until the commit.
    pub fn temp_of(&self, target: &Path) -> Option<&Path> {
        let real = resolve(target);
        self.ready
            .iter()
            .find(|r| r.target() == real.as_path() || r.target() == target)
            .map(Ready::temp_path)
    }

    /// Rename every output into place.
    pub fn commit(self) -> CliResult {
        cleanup::commit_all(self.ready)?;
        for d in self.dirs {
            d.keep();
        }
        Ok(())
    }
}

/// A directory for outputs: checked now (it exists, or its parent does),
/// created by [`OutDir::create`] only when the outputs are written, and
/// removed again (what this run made of it) if the run fails.
pub struct OutDir {
    path: PathBuf,
}

impl OutDir {
    /// Check that `dir` can hold the outputs.
    pub fn check(dir: &Path) -> CliResult<Self> {
        let shown = dir.display();
        match fs::metadata(dir) {
            Ok(m) if m.is_dir() => {}
            Ok(_) => {
                return Err(CliError::input(format!(
                    "{shown}: cannot write figures: not a directory"
                )))
            }
            Err(_) => {
                let mut p = dir.to_path_buf();
                // the nearest existing ancestor must be a directory
                while !p.exists() {
                    match p.parent() {
                        Some(q) if !q.as_os_str().is_empty() => p = q.to_path_buf(),
                        _ => {
                            p = PathBuf::from(".");
                            break;
                        }
                    }
                }
                if !p.is_dir() {
                    return Err(CliError::input(format!(
                        "{shown}: cannot create directory: {} is not a directory",
                        p.display()
                    )));
                }
            }
        }
        Ok(OutDir {
            path: dir.to_path_buf(),
        })
    }

    /// Create the directory (and parents); what it made is removed again
    /// unless the guard is kept (added to the run's [`Pending`]).
    pub fn create(&self) -> CliResult<(&Path, DirGuard)> {
        Ok((&self.path, create_dir(&self.path)?))
    }
}

/// Create an output directory (and parents), removed again (what was made
/// of it) unless the guard is kept.
pub fn create_dir(dir: &Path) -> CliResult<DirGuard> {
    DirGuard::create(dir).map_err(|e| {
        CliError::input(format!(
            "{}: cannot create directory: {}",
            dir.display(),
            io_message(&e)
        ))
    })
}

/// Print to standard output and flush. A closed pipe (e.g. `| head`) is
/// not an error; any other failure (e.g. a full disk) is.
pub fn print_stdout(text: &str) -> CliResult {
    let mut o = io::stdout().lock();
    match o.write_all(text.as_bytes()).and_then(|()| o.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(CliError::input(format!(
            "standard output: cannot write: {}",
            io_message(&e)
        ))),
    }
}

/// A piece of an output's text: the first `len` bytes of its buffer. The
/// buffer keeps its length (zeros, then old text) from batch to batch, so
/// rows are written straight into it, in place, without zeroing it again
/// (safe code writes only into initialised bytes) or copying them.
#[derive(Default)]
pub(crate) struct TextPiece {
    text: Vec<u8>,
    len: usize,
}

impl TextPiece {
    /// The text.
    pub(crate) fn bytes(&self) -> &[u8] {
        &self.text[..self.len]
    }

    /// The buffer, at least `need` bytes long (grown with zeros; a fresh
    /// one is fresh zeroed pages, not touched until written). The text is
    /// then set by [`TextPiece::set_len`].
    pub(crate) fn room(&mut self, need: usize) -> &mut Vec<u8> {
        if self.text.len() < need {
            if self.text.is_empty() {
                self.text = vec![0; need];
            } else {
                self.text.resize(need, 0);
            }
        }
        &mut self.text
    }

    /// The text is the buffer's first `len` bytes.
    pub(crate) fn set_len(&mut self, len: usize) {
        assert!(len <= self.text.len(), "a piece's text is in its buffer");
        self.len = len;
    }
}
