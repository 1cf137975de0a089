//! The one error kind that commands tell apart by exit code: input or configuration that the
//! command cannot act on. Everything else that goes wrong is a failure of the work itself.

/// Bad input or configuration (a flag, a file named on the command line, a folder that holds
/// something else): nothing was done. The CLI exits 2 for it, 1 for any other error.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Usage(pub String);

/// `anyhow::bail!` for a [`Usage`] error.
#[macro_export]
macro_rules! bail_usage {
    ($($arg:tt)*) => {
        return Err(anyhow::Error::new($crate::error::Usage(format!($($arg)*))))
    };
}

/// A [`Usage`] error as an `anyhow::Error`, for `map_err` and `ok_or_else`.
pub fn usage(message: impl std::fmt::Display) -> anyhow::Error {
    anyhow::Error::new(Usage(message.to_string()))
}
