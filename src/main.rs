//! The `larson` binary: parse, dispatch, print the error once.

mod cli;
mod commands;
#[cfg(unix)]
mod oom;

/// Out of memory is an error that says so, not an abort (`oom.rs`).
#[cfg(unix)]
#[global_allocator]
static ALLOCATOR: oom::Reporting = oom::Reporting;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    // A closed pipe (`larson run | head`) ends the process quietly, as it does
    // for other Unix tools, instead of a panic in println!.
    #[cfg(unix)]
    // A non-interactive shell starts background jobs with SIGINT ignored
    // (`larson sweep … &` in a script): Ctrl-C and `kill -INT` must still stop
    // them, so SIGINT gets its default back (`run` then installs its own).
    // SAFETY: called before any thread starts; SIG_DFL and SIG_IGN are valid dispositions.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
        libc::signal(libc::SIGINT, libc::SIG_DFL);
        // Past a file-size limit (`ulimit -f`) a write fails with EFBIG and
        // the error names the file, instead of SIGXFSZ ending the process
        // with no word.
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    // Rayon sizes its pool from RAYON_NUM_THREADS unchecked: a huge value
    // spawns threads until the machine gives out. Bounded as --threads is.
    if let Some(v) = std::env::var_os("RAYON_NUM_THREADS") {
        let text = v.to_string_lossy();
        let ok = text
            .trim()
            .parse::<usize>()
            .is_ok_and(|n| n <= larson::studies::sweep::MAX_THREADS);
        if !ok {
            use std::io::Write as _;
            let _ = writeln!(
                std::io::stderr().lock(),
                "error: RAYON_NUM_THREADS = {text} is not accepted: an integer from 0 (all cores) to {}",
                larson::studies::sweep::MAX_THREADS
            );
            return ExitCode::FAILURE;
        }
    }
    let cli = cli::Cli::parse();
    match commands::dispatch(cli) {
        Ok(code) => code,
        Err(err) => {
            use std::io::Write as _;
            // Said once; if even stderr cannot take it, the exit code still does.
            let _ = writeln!(std::io::stderr().lock(), "error: {err:#}");
            ExitCode::FAILURE
        }
    }
}
