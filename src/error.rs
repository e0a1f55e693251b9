//! The crate's typed errors.
//!
//! Every error that comes from bad input names the file (or the built-in scene) and, where
//! it is known, the line or the element at fault, so that the command-line tool can print
//! it as one line.

use std::path::{Path, PathBuf};

/// Where a problem was found: a file on disk, or a built-in scene's name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Source(pub String);

impl Source {
    /// A source that is a file path.
    pub fn path(p: &Path) -> Self {
        Source(p.display().to_string())
    }
}

impl std::fmt::Display for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Errors of the library. Display gives one line, prefixed by the file it concerns.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be opened, read or written.
    #[error("{path}: {action}: {source}")]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// What was attempted ("cannot read", "cannot write", ...).
        action: &'static str,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The file's syntax is broken at a known line (1-based).
    #[error("{file}:{line}: {message}")]
    Syntax {
        /// The file concerned.
        file: Source,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The content parses but is not acceptable (out-of-range index, NaN, ρ ≥ 1, ...).
    #[error("{file}: {message}")]
    Invalid {
        /// The file or built-in scene concerned.
        file: Source,
        /// What is wrong, naming the element where it is known.
        message: String,
    },
    /// An option given on the command line or to a library call is out of range.
    #[error("invalid option: {0}")]
    Option(String),
    /// A named setting is out of range: `option` is its field name (`link_error` of
    /// `SolveOptions`, `samples` of the Monte Carlo options), which the command-line tool
    /// shows as its flag (`--link-error`).
    #[error("invalid option: {option} {message}")]
    Setting {
        /// The field name.
        option: &'static str,
        /// What is wrong with its value, as a clause following the name.
        message: String,
    },
}

impl Error {
    /// An [`Error::Io`] for reading `path`.
    pub fn read(path: &Path, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            action: "cannot read",
            source,
        }
    }

    /// An [`Error::Io`] for writing `path`.
    pub fn write(path: &Path, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            action: "cannot write",
            source,
        }
    }

    /// An [`Error::Invalid`] about `source`.
    pub fn invalid(source: &Source, message: impl Into<String>) -> Self {
        Error::Invalid {
            file: source.clone(),
            message: message.into(),
        }
    }

    /// An [`Error::Setting`] about the field `option`.
    pub fn setting(option: &'static str, message: impl Into<String>) -> Self {
        Error::Setting {
            option,
            message: message.into(),
        }
    }

    /// The one-line message `hofcr` prints after `error: `: [`Display`](std::fmt::Display),
    /// with a [`Error::Setting`] named by its command-line flag (`link_error` →
    /// `--link-error`). The Python package raises it too (its keywords are the flags'
    /// names with `_`).
    pub fn flag_message(&self) -> String {
        match self {
            Error::Setting { option, message } => {
                format!("invalid option: --{} {message}", option.replace('_', "-"))
            }
            e => e.to_string(),
        }
    }

    /// An [`Error::Syntax`] at `line` (1-based) of `source`.
    pub fn syntax(source: &Source, line: usize, message: impl Into<String>) -> Self {
        Error::Syntax {
            file: source.clone(),
            line,
            message: message.into(),
        }
    }
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
