//! Library errors. Each variant names the offending value and what is accepted,
//! so the binary can print it on one line and exit non-zero.

use std::path::PathBuf;

/// Everything the library can refuse or fail at.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A parameter outside its accepted range.
    #[error("{name} = {value} is not accepted: {accepted}")]
    InvalidParameter {
        /// The parameter's name, as the CLI flag spells it (e.g. `--alpha`).
        name: &'static str,
        /// The offending value, as given.
        value: String,
        /// The accepted range or set, in words.
        accepted: String,
    },
    /// An unknown scene name.
    #[error("unknown scene '{0}': accepted are fig1, fig2, fig3, fig4, fig5, fig6 (fig6a, fig6b), see `larson scenes`")]
    UnknownScene(String),
    /// A malformed initial-conditions file.
    #[error("{path}: {message}")]
    InitialConditions {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the row and column where known.
        message: String,
    },
    /// A position or velocity that stopped being finite.
    #[error("non-finite {quantity} of body {id} at step {step} (t = {time_tff:.4} t_ff): the run is stopped; try a smaller --dt or the adaptive step")]
    NonFinite {
        /// The step at which it was found.
        step: u64,
        /// Simulated time in free-fall times.
        time_tff: f64,
        /// The body's id.
        id: u32,
        /// "position" or "velocity".
        quantity: &'static str,
    },
    /// The adaptive step fell below its floor.
    #[error("time step {dt:.3e} fell below the floor {floor:.1e} at step {step} (t = {time_tff:.4} t_ff): {hint}")]
    StepCollapsed {
        /// The step.
        step: u64,
        /// Simulated time in free-fall times.
        time_tff: f64,
        /// The step size that was chosen.
        dt: f64,
        /// The floor.
        floor: f64,
        /// What to change, from the closest pair and the merging setting.
        hint: String,
    },
    /// The energy-budget residual exceeded the user's limit.
    #[error("energy-budget residual {residual:.3e} exceeds --max-energy-error {limit:.3e} at step {step} (t = {time_tff:.4} t_ff)")]
    EnergyError {
        /// The step.
        step: u64,
        /// Simulated time in free-fall times.
        time_tff: f64,
        /// |residual| / |E0|.
        residual: f64,
        /// The limit.
        limit: f64,
    },
    /// An I/O failure, with the file it concerned. (The I/O error is part of
    /// the message, not a separate `source`, so a chain printed with `{:#}`
    /// does not say it twice.)
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        error: std::io::Error,
    },
    /// A recording that cannot be read (missing, not a recording, corrupted).
    #[error("{path}: {message}")]
    Recording {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A recorder failed.
    #[error("recorder: {0}")]
    Recorder(String),
    /// A chart, figure, table or CSV could not be written.
    #[error("{path}: {message}")]
    Output {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// A sweep CSV that cannot be read (wrong columns, malformed row).
    #[error("{path}: {message}")]
    SweepCsv {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the row where known.
        message: String,
    },
}

/// Library result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Shorthand for [`Error::Output`].
    pub fn output(path: impl Into<PathBuf>, message: impl ToString) -> Self {
        Self::Output {
            path: path.into(),
            message: message.to_string(),
        }
    }

    /// Shorthand for [`Error::InvalidParameter`].
    pub fn invalid(name: &'static str, value: impl ToString, accepted: impl Into<String>) -> Self {
        Self::InvalidParameter {
            name,
            value: compact(value.to_string()),
            accepted: accepted.into(),
        }
    }
}

/// A number as the user would write it: `1e300`, not its 301 digits (Rust's
/// `Display` for floats never uses an exponent). Anything else is unchanged.
pub fn compact(text: String) -> String {
    // An integer is printed as it is, every digit (a count of u64::MAX is
    // 18446744073709551615, not 1.8e19).
    if text.parse::<u128>().is_ok() || text.parse::<i128>().is_ok() {
        return text;
    }
    match text.parse::<f64>() {
        Ok(x) if text.len() > 16 && x.is_finite() => format!("{x:e}"),
        _ => text,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integers_print_every_digit() {
        let e = Error::invalid("--n", u64::MAX, "2 to 100000");
        assert!(
            e.to_string()
                .contains("--n = 18446744073709551615 is not accepted"),
            "{e}"
        );
    }

    #[test]
    fn huge_and_tiny_values_print_with_an_exponent() {
        let e = Error::invalid("--extent", 1e300, "at most 1000");
        assert_eq!(
            e.to_string(),
            "--extent = 1e300 is not accepted: at most 1000"
        );
        assert!(Error::invalid("--dt", 1e-300, "x")
            .to_string()
            .starts_with("--dt = 1e-300 "));
        // Ordinary values and non-numbers as given.
        assert!(Error::invalid("--alpha", 1.5, "x")
            .to_string()
            .starts_with("--alpha = 1.5 "));
        assert!(Error::invalid("--seeds", 99999999999u64, "x")
            .to_string()
            .starts_with("--seeds = 99999999999 "));
        assert!(Error::invalid("--kernel", "avx9", "x")
            .to_string()
            .starts_with("--kernel = avx9 "));
    }
}
