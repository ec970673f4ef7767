//! The crate's error type.

use thiserror::Error as ThisError;

/// Everything that can go wrong in [`Pipeline::run`](crate::Pipeline::run) and the readers.
///
/// Variants separate "the input or the parameters are unusable" (all but [`Error::Internal`])
/// from "recurve has a bug" ([`Error::Internal`]).
#[derive(Debug, ThisError)]
#[non_exhaustive]
pub enum Error {
    /// Fewer usable points than the pipeline needs (returned for 0–2 points, or when all points
    /// coincide).
    #[error("too few distinct points: found {found}, need at least {needed}")]
    TooFewPoints {
        /// Number of distinct usable points found.
        found: usize,
        /// Minimum number needed.
        needed: usize,
    },
    /// A point has a NaN or infinite coordinate.
    #[error("point {index} has a non-finite coordinate")]
    NonFinite {
        /// Zero-based index of the offending point.
        index: usize,
    },
    /// A parameter is out of its valid range.
    #[error("invalid parameter {name}: {message}")]
    InvalidParam {
        /// The parameter's name as in [`Params`](crate::Params) (and the CLI flag).
        name: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// The grid would need more cells than allowed ([`GridParams::max_cells`](crate::GridParams::max_cells)).
    /// Returned before anything is allocated.
    #[error(
        "grid of {nx} x {ny} cells exceeds the limit of {limit} cells (lower --depth, \
         or raise the limit with --max-cells / GridParams::max_cells)"
    )]
    GridTooLarge {
        /// Cells along x (with padding).
        nx: usize,
        /// Cells along y (with padding).
        ny: usize,
        /// The limit in force.
        limit: usize,
    },
    /// More points than allowed ([`GridParams::max_points`](crate::GridParams::max_points)).
    /// The readers return it as soon as the count passes the limit, before storing the rest;
    /// [`Pipeline::run`](crate::Pipeline::run) before any stage.
    #[error(
        "at least {found} points exceed the limit of {limit} points (raise it with --max-points / \
         GridParams::max_points)"
    )]
    TooManyPoints {
        /// Points found (for a reader: the limit plus one, where it stopped reading).
        found: usize,
        /// The limit in force.
        limit: usize,
    },
    /// The input's bounding box is too small or too large for `f64` arithmetic: its longer
    /// side (or its inverse) is zero, subnormal or infinite, e.g. points spread over 10⁻³¹⁰ or
    /// from −10³⁰⁸ to 10³⁰⁸. Rescale the input.
    #[error(
        "the points span {span:e} units, outside the usable range {min:e} to {max:e} \
         (rescale the input)"
    )]
    SpanOutOfRange {
        /// The longer side of the input's bounding box (may be infinite).
        span: f64,
        /// Smallest usable span.
        min: f64,
        /// Largest usable span.
        max: f64,
    },
    /// A line of a text input could not be parsed.
    #[error("line {line}: {message}")]
    Parse {
        /// One-based line number.
        line: usize,
        /// What is wrong with the line.
        message: String,
    },
    /// A file is not valid in its format (binary layout, header, image, ...).
    #[error("{format}: {message}")]
    Format {
        /// The format's name ("PLY", "LAS", "npy", ...).
        format: &'static str,
        /// What is wrong, with the byte offset or record where it is known.
        message: String,
    },
    /// An error reading the named file or stream (the readers of [`io`](crate::io) wrap their
    /// errors in this, so every message names its file).
    // Not a `#[source]`: the message already includes it, and error reporters that print the
    // chain (anyhow's `{:#}`) would print it twice.
    #[error("{file}: {error}")]
    InFile {
        /// The file name as given to the reader.
        file: String,
        /// What went wrong.
        error: Box<Error>,
    },
    /// A stage produced an output that violates its invariants: a bug in recurve.
    #[error("internal error (please report): {0}")]
    Internal(String),
}

impl Error {
    /// Wraps this error in [`Error::InFile`] naming `file` (unless it already names a file).
    pub fn in_file(self, file: &str) -> Error {
        match self {
            e @ Error::InFile { .. } => e,
            e => Error::InFile {
                file: file.to_string(),
                error: Box::new(e),
            },
        }
    }

    /// A [`Error::Format`] error.
    pub fn format(format: &'static str, message: impl Into<String>) -> Error {
        Error::Format {
            format,
            message: message.into(),
        }
    }
}

/// Shorthand for `Result<T, recurve::Error>`.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A violated invariant of a stage output, found by a `validate` method.
#[derive(Debug, Clone, PartialEq, ThisError)]
#[error("{stage}: {message}")]
pub struct InvariantError {
    /// The stage whose output is invalid.
    pub stage: &'static str,
    /// What is wrong.
    pub message: String,
}

impl InvariantError {
    /// Creates an invariant error.
    pub fn new(stage: &'static str, message: impl Into<String>) -> Self {
        InvariantError {
            stage,
            message: message.into(),
        }
    }
}

impl From<InvariantError> for Error {
    fn from(e: InvariantError) -> Self {
        Error::Internal(e.to_string())
    }
}
