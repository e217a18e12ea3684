//! The one error type of this crate. Every variant that touches the file system names the path
//! involved, so a failed command can say which output it could not produce.

use std::io;
use std::path::PathBuf;

/// Why a table, summary, plot or picture could not be produced.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// Creating, writing, syncing or renaming a file failed.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file that could not be written.
        path: PathBuf,
        /// The operating system's error.
        source: io::Error,
    },

    /// Opening or reading a file failed.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file that could not be read.
        path: PathBuf,
        /// The operating system's error.
        source: io::Error,
    },

    /// A CSV file could not be parsed into a table.
    #[error("bad CSV in {path}: {message}")]
    Csv {
        /// The CSV file.
        path: PathBuf,
        /// What is wrong: the CSV parser's message, or the line and column of a cell that is not a
        /// number.
        message: String,
    },

    /// A value could not be serialised to JSON.
    #[error("cannot serialise JSON for {path}: {source}")]
    Json {
        /// The file the JSON was to be written to.
        path: PathBuf,
        /// serde_json's error.
        source: serde_json::Error,
    },

    /// A table was built with no columns, repeated column names or ragged rows.
    #[error("bad table: {0}")]
    Table(String),

    /// A plot or picture description cannot be drawn as given (unknown column, empty window,
    /// non-positive scale, too many frames, ...).
    #[error("cannot draw {path}: {message}")]
    Spec {
        /// The output the description was for.
        path: PathBuf,
        /// What cannot be drawn, and why.
        message: String,
    },

    /// The drawing library or an image encoder failed.
    #[error("cannot render {path}: {message}")]
    Render {
        /// The output being drawn.
        path: PathBuf,
        /// The drawing library's or encoder's message.
        message: String,
    },
}
