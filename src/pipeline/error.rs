//! The pipeline's errors: what the caller gave wrong, a file that cannot be read or written, a
//! file that is not what it should be, a failed stage, an interruption.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A value given by the caller is wrong: the argument (`start`, `order`, `configs_per_hole`,
    /// …) and what was expected.
    #[error("{field}: {message}")]
    Invalid { field: String, message: String },
    /// A file cannot be read or written; the message names it.
    #[error("{message}")]
    Io { path: PathBuf, kind: std::io::ErrorKind, message: String },
    /// A file (task, library, plan) read but wrong: the message names the file and the field.
    #[error("{0}")]
    Format(String),
    /// The task file.
    #[error(transparent)]
    Task(#[from] crate::task::TaskError),
    /// A stage cannot be done (e.g. the collision model of the task cannot be built).
    #[error("{0}")]
    Failed(String),
    /// Stopped by the stop flag; what was finished is kept (and written, where the stage writes).
    #[error("interrupted")]
    Interrupted,
}

impl Error {
    pub fn invalid(field: &str, message: impl Into<String>) -> Error {
        Error::Invalid { field: field.to_string(), message: message.into() }
    }

    /// Reading or writing `path` failed with `e`; `what`: "read library", "write", ….
    pub fn io(path: &std::path::Path, what: &str, e: &std::io::Error) -> Error {
        Error::Io { path: path.to_path_buf(), kind: e.kind(), message: format!("cannot {what} `{}`: {e}", path.display()) }
    }
}
