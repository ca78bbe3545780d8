//! `larson validate`.

use std::process::ExitCode;

use crate::cli::ValidateArgs;

pub fn validate(_args: ValidateArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not yet")
}
