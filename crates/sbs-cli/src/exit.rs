//! Exit codes: 0 success, 1 failure while running, 2 bad input (file, argument, value).

use std::fmt;

/// Bad user input: a file, argument or value the command cannot use. `main` prints it
/// and exits with code 2. Wrap any error whose cause is the user's input in this.
#[derive(Debug)]
pub struct InputError(pub String);

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

impl From<sbs_config::ConfigError> for InputError {
    fn from(e: sbs_config::ConfigError) -> Self {
        InputError(e.to_string())
    }
}

/// Shorthand: an `anyhow::Error` that exits with code 2.
pub fn input_error(message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(InputError(message.into()))
}

/// The process exit code for an error: 2 if any cause in its chain is an [`InputError`].
pub fn code_for(e: &anyhow::Error) -> u8 {
    if e.chain().any(|c| c.downcast_ref::<InputError>().is_some()) {
        2
    } else {
        1
    }
}
