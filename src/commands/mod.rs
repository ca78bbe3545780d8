//! One module per subcommand.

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
        eprintln!("warning: {old_flag} is deprecated and goes in the next release; use {new_flag}");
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
        Command::Sweep(args) => sweep::sweep(args),
        Command::Validate(args) => validate::validate(args),
        Command::Figure(args) => figure::figure(args),
    }
}
