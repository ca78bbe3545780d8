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

/// The file a path names, spelled one way: absolute, `.` and `..` resolved,
/// links followed as far as the path exists (so `a.rrd`, `./a.rrd` and
/// `dir/../a.rrd` compare equal before any of them is written).
pub(crate) fn canonical(path: &std::path::Path) -> std::path::PathBuf {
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

/// Refuses two outputs that name one file (by [`canonical`] path), before
/// anything is written: `outputs` are (flag, path).
pub(crate) fn distinct_outputs(outputs: &[(&str, &std::path::Path)]) -> anyhow::Result<()> {
    for (i, (flag_a, a)) in outputs.iter().enumerate() {
        for (flag_b, b) in &outputs[i + 1..] {
            if canonical(a) == canonical(b) {
                anyhow::bail!(
                    "{flag_a} {} and {flag_b} {} are the same file: give each output its own path",
                    a.display(),
                    b.display()
                );
            }
        }
    }
    Ok(())
}
