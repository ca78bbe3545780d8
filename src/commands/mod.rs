//! One module per subcommand.

/// `println!` that returns an error instead of panicking when standard output
/// cannot be written (`> /dev/full`): the error is reported once, by `main`.
macro_rules! out {
    () => {
        out!("")
    };
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
            .map_err(|e| anyhow::anyhow!("cannot write to standard output: {e}"))?
    }};
}

/// `eprintln!` that never panics: a warning that cannot be written is dropped.
macro_rules! note {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($arg)*);
    }};
}

mod bench;
mod figure;
mod precision;
mod print;
mod readback;
mod run;
mod scenes;
mod sweep;
mod validate;

use std::process::ExitCode;

/// Takes a deprecated spelling's value (with a warning on stderr) when the
/// new one was not given.
pub(crate) fn deprecated<T>(
    new: Option<T>,
    old: Option<T>,
    old_flag: &str,
    new_flag: &str,
) -> Option<T> {
    if old.is_some() {
        note!("warning: {old_flag} is deprecated and goes in the next release; use {new_flag}");
    }
    new.or(old)
}

use crate::cli::{Cli, Command};

/// Runs the chosen subcommand.
pub fn dispatch(cli: Cli) -> anyhow::Result<ExitCode> {
    #[cfg(unix)]
    announce_stop_signals(matches!(cli.command, Command::Sweep(_)));
    match cli.command {
        Command::Run(args) => run::run(args),
        Command::Scenes(args) => scenes::scenes(args),
        Command::Bench(args) => bench::bench(args),
        Command::Events(args) => readback::events(args),
        Command::Inspect(args) => readback::inspect(args),
        Command::Compare(args) => readback::compare(args),
        Command::Spectrum(args) => readback::spectrum(args),
        Command::Sweep(args) => sweep::sweep(args),
        Command::Validate(args) => validate::validate(args),
        Command::Figure(args) => figure::figure(args),
    }
}

/// `n` and the noun, singular for one: "1 object", "2 objects".
pub(crate) fn count(n: impl Into<u64>, one: &str, many: &str) -> String {
    let n = n.into();
    format!("{n} {}", if n == 1 { one } else { many })
}

/// Opens a recording, named as what the process does should it run out of
/// memory reading it.
pub(crate) fn open_recording(path: &std::path::Path) -> larson::error::Result<larson::Recording> {
    #[cfg(unix)]
    crate::oom::doing(format!("reading {}", path.display()));
    larson::Recording::open(path)
}

/// Whether a stop signal's message adds the sweep's resume hint.
#[cfg(unix)]
static SWEEP_HINT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Ctrl-C, SIGTERM and SIGHUP keep their action (the process ends at once,
/// by the signal, exit status 128 + its number) but say so first, naming the
/// signal: without a word a batch log shows only a silent 143. `larson run`
/// replaces these once its set-up is done (it then finishes the step and
/// closes its outputs); a hang-up ignored on purpose (`nohup`) stays
/// ignored.
#[cfg(unix)]
fn announce_stop_signals(sweep: bool) {
    extern "C" fn announce(signal: libc::c_int) {
        let name: &[u8] = match signal {
            libc::SIGTERM => b"SIGTERM",
            libc::SIGHUP => b"SIGHUP",
            _ => b"SIGINT",
        };
        let tail: &[u8] = if SWEEP_HINT.load(std::sync::atomic::Ordering::Relaxed) {
            b": the rows of the runs that finished are in the output; the same command resumes from them\n"
        } else {
            b" before it finished\n"
        };
        // SAFETY: write(2), signal(2) and raise(3) are async-signal-safe; the
        // buffers are static.
        unsafe {
            let head = b"\nlarson: stopped by ";
            libc::write(2, head.as_ptr().cast(), head.len());
            libc::write(2, name.as_ptr().cast(), name.len());
            libc::write(2, tail.as_ptr().cast(), tail.len());
            libc::signal(signal, libc::SIG_DFL);
            libc::raise(signal);
        }
    }
    SWEEP_HINT.store(sweep, std::sync::atomic::Ordering::Relaxed);
    for signal in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
        // SAFETY: a query (null new action) into a zeroed, owned sigaction,
        // then a handler that only writes static bytes and re-raises.
        unsafe {
            let mut old: libc::sigaction = std::mem::zeroed();
            if libc::sigaction(signal, std::ptr::null(), &mut old) == 0
                && old.sa_sigaction == libc::SIG_IGN
            {
                continue;
            }
            libc::signal(signal, announce as *const () as libc::sighandler_t);
        }
    }
}

/// The file a path names, spelled one way: absolute, `.` and `..` resolved,
/// links followed as far as the path exists, and a link that points at a
/// file not yet written followed too (so `a.rrd`, `./a.rrd`, `dir/../a.rrd`
/// and a dangling link to `a.rrd` compare equal before any is written).
pub(crate) fn canonical(path: &std::path::Path) -> std::path::PathBuf {
    canonical_within(path, 0)
}

/// [`canonical`], at most 40 links deep (the kernel's own limit).
fn canonical_within(path: &std::path::Path, depth: usize) -> std::path::PathBuf {
    if let Ok(p) = std::fs::canonicalize(path) {
        return p;
    }
    let absolute = std::env::current_dir()
        .map(|d| d.join(path))
        .unwrap_or_else(|_| path.to_path_buf());
    let mut out = std::path::PathBuf::new();
    for part in absolute.components() {
        match part {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    // A dangling link: where it points, resolved in turn.
    if depth < 40 {
        let is_link = std::fs::symlink_metadata(&out).is_ok_and(|m| m.file_type().is_symlink());
        if let (true, Ok(target)) = (is_link, std::fs::read_link(&out)) {
            let base = out.parent().map(|d| d.join(&target)).unwrap_or(target);
            return canonical_within(&base, depth + 1);
        }
    }
    // The longest existing ancestor, with its links resolved.
    let mut existing = out.clone();
    let mut rest = Vec::new();
    while !existing.exists() {
        match existing.file_name() {
            Some(name) => rest.push(name.to_owned()),
            None => break,
        }
        if !existing.pop() {
            break;
        }
    }
    let mut resolved = std::fs::canonicalize(&existing).unwrap_or(existing);
    for name in rest.into_iter().rev() {
        resolved.push(name);
    }
    resolved
}

/// Whether two paths name one file: the same device and inode when both
/// exist (so a hard link or a link through a folder is caught), the same
/// [`canonical`] path otherwise.
pub(crate) fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => canonical(a) == canonical(b),
    }
}

/// Refuses two outputs that name one file ([`same_file`]), and an output
/// that is one of the inputs, before anything is written: `outputs` and
/// `inputs` are (flag, path).
pub(crate) fn distinct_outputs(
    outputs: &[(&str, &std::path::Path)],
    inputs: &[(&str, &std::path::Path)],
) -> anyhow::Result<()> {
    for (i, (flag_a, a)) in outputs.iter().enumerate() {
        for (flag_b, b) in &outputs[i + 1..] {
            if same_file(a, b) {
                anyhow::bail!(
                    "{flag_a} {} and {flag_b} {} are the same file: give each output its own path",
                    a.display(),
                    b.display()
                );
            }
        }
        for (flag_in, input) in inputs {
            if same_file(a, input) {
                anyhow::bail!(
                    "{flag_a} {} is the file {flag_in} {} reads: an output may not overwrite an input; give it another path",
                    a.display(),
                    input.display()
                );
            }
        }
    }
    Ok(())
}

/// Exclusive advisory locks on a run's output files, held while they are
/// written, so a second `larson run` (or a merge) naming the same file is
/// refused instead of both writing it. A path that exists and is not a
/// regular file (a FIFO, a device) is not locked: opening a FIFO would wait
/// for its reader.
pub(crate) struct OutputLocks {
    _files: Vec<std::fs::File>,
}

/// Takes [`OutputLocks`] on `outputs` (flag, path), creating each file empty
/// if it is missing (it would be created next anyway) and leaving an
/// existing one's bytes alone.
pub(crate) fn lock_outputs(outputs: &[(&str, &std::path::Path)]) -> anyhow::Result<OutputLocks> {
    let mut files = Vec::new();
    for (flag, path) in outputs {
        if std::fs::metadata(path).is_ok_and(|m| !m.is_file()) {
            continue;
        }
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(|e| anyhow::anyhow!("{flag} {}: cannot open: {e}", path.display()))?;
        match file.try_lock() {
            Ok(()) => files.push(file),
            Err(std::fs::TryLockError::WouldBlock) => anyhow::bail!(
                "{flag} {}: another larson process is writing this file (it holds its lock): wait for it to finish, or give this output another path",
                path.display()
            ),
            Err(std::fs::TryLockError::Error(e)) => {
                anyhow::bail!("{flag} {}: cannot lock: {e}", path.display())
            }
        }
    }
    Ok(OutputLocks { _files: files })
}
