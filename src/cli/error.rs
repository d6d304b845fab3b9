//! The one error type of the command line and its exit codes (docs/EXIT_CODES.md):
//!
//! | code | meaning |
//! |---|---|
//! | 0 | success |
//! | 1 | the command ran and did not succeed (no solution, a failed run or drive) |
//! | 2 | bad input the user must fix: a file, a flag, a value out of range |
//!
//! Commands return `Result<(), CliError>`; `main` prints the error once and exits with its code.

use crate::diag::Diagnostics;
use std::path::Path;
use std::process::ExitCode;

/// Why a command did not succeed.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Input to fix: every problem with its file, line:column and field (exit 2).
    #[error("{0}")]
    BadInput(Diagnostics),
    /// The command ran and did not succeed (exit 1). The message may be empty when the command
    /// has already said why in its report.
    #[error("{0}")]
    Unsuccessful(String),
}

/// Exit code for input the user must fix.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code for a run that did not succeed.
pub const EXIT_UNSUCCESSFUL: u8 = 1;

impl CliError {
    /// A bad command-line argument.
    pub fn flag(field: &str, message: impl Into<String>) -> CliError {
        CliError::BadInput(Diagnostics::single(
            Path::new("<command line>"),
            None,
            Some(field),
            message.into(),
        ))
    }

    /// A run that did not succeed, with the reason.
    pub fn unsuccessful(message: impl Into<String>) -> CliError {
        CliError::Unsuccessful(message.into())
    }

    pub fn code(&self) -> u8 {
        match self {
            CliError::BadInput(_) => EXIT_BAD_INPUT,
            CliError::Unsuccessful(_) => EXIT_UNSUCCESSFUL,
        }
    }

    /// Print the error to stderr the way every command does, and return the exit code.
    pub fn report(&self) -> ExitCode {
        match self {
            CliError::BadInput(d) => {
                eprintln!("{d}");
                eprintln!("{} problem{} found", d.len(), if d.len() == 1 { "" } else { "s" });
            }
            CliError::Unsuccessful(m) if !m.is_empty() => eprintln!("{m}"),
            CliError::Unsuccessful(_) => {}
        }
        ExitCode::from(self.code())
    }
}

impl From<Diagnostics> for CliError {
    fn from(d: Diagnostics) -> CliError {
        CliError::BadInput(d)
    }
}

/// What every command returns.
pub type CliResult<T = ()> = Result<T, CliError>;
