//! Error types of the readers and writers.
//!
//! Every error names the file; parse errors also name the place (1-based line for text formats,
//! byte offset in the decompressed stream for binary ones) and say what is wrong, so that
//! `Display` alone is a usable message for a person:
//! `face_holes.off: line 812: face index 1203 out of range (1148 vertices)`.

use std::fmt;
use std::path::PathBuf;

/// Where in a file a parse error was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// A line of a text file, 1-based.
    Line(usize),
    /// A byte offset into the (decompressed) stream, 0-based.
    Byte(u64),
    /// The end of the file (something was missing), or the file as a whole.
    EndOfFile,
    /// An element of a structured document (glTF): its kind (`"accessor"`, `"mesh"`,
    /// `"buffer"`…) and, for an element of an array, its 0-based index.
    Element {
        /// The kind of element, as glTF names it in the singular.
        kind: &'static str,
        /// Its index in the document's array of that kind (`None`: a single element).
        index: Option<u64>,
    },
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(line) => write!(f, "line {line}"),
            Location::Byte(byte) => write!(f, "byte {byte}"),
            Location::EndOfFile => f.write_str("end of file"),
            Location::Element {
                kind,
                index: Some(i),
            } => write!(f, "{kind} {i}"),
            Location::Element { kind, index: None } => f.write_str(kind),
        }
    }
}

/// An error while reading a mesh file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("cannot read {}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file name does not tell a format alof reads.
    #[error(
        "{}: unknown mesh format: expected a file name ending in .obj, .off, .ply, .stl, .glb \
         or .gltf (optionally followed by .gz)",
        path.display()
    )]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// The path is a directory, not a file.
    #[error("{}: is a directory, not a mesh file", path.display())]
    IsDirectory {
        /// The directory.
        path: PathBuf,
    },
    /// The file content is not a valid mesh of its format.
    #[error("{file}: {location}: {message}")]
    Parse {
        /// The file name as given to the reader.
        file: String,
        /// Where the problem was found.
        location: Location,
        /// What is wrong (and, where useful, what to do).
        message: String,
    },
}

/// An error while writing a file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WriteError {
    /// The folder that should hold the file does not exist.
    #[error("cannot write {}: folder {} does not exist (create it first)", path.display(), folder.display())]
    MissingFolder {
        /// The file that was to be written.
        path: PathBuf,
        /// Its missing parent folder.
        folder: PathBuf,
    },
    /// The parent of the file exists but is not a folder.
    #[error("cannot write {}: {} is not a folder", path.display(), folder.display())]
    NotAFolder {
        /// The file that was to be written.
        path: PathBuf,
        /// Its parent, which is a file.
        folder: PathBuf,
    },
    /// The destination is a directory.
    #[error("cannot write {}: it is a directory; give a file name", path.display())]
    IsDirectory {
        /// The directory.
        path: PathBuf,
    },
    /// Creating, writing, syncing or renaming failed (no permission, disk full, invalid data…).
    /// Nothing was left behind and an existing file at `path` is untouched.
    #[error("cannot write {}", path.display())]
    Io {
        /// The file that was to be written.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

/// A parse error before it is given a file name (internal to the readers).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ParseError {
    pub(crate) location: Location,
    pub(crate) message: String,
}

impl ParseError {
    pub(crate) fn new(location: Location, message: impl Into<String>) -> Self {
        ParseError {
            location,
            message: message.into(),
        }
    }

    pub(crate) fn line(line: usize, message: impl Into<String>) -> Self {
        Self::new(Location::Line(line), message)
    }

    pub(crate) fn byte(byte: usize, message: impl Into<String>) -> Self {
        Self::new(Location::Byte(byte as u64), message)
    }

    pub(crate) fn eof(message: impl Into<String>) -> Self {
        Self::new(Location::EndOfFile, message)
    }

    pub(crate) fn with_file(self, file: &str) -> ReadError {
        ReadError::Parse {
            file: file.to_string(),
            location: self.location,
            message: self.message,
        }
    }
}

/// Result of the internal parsers.
pub(crate) type PResult<T> = Result<T, ParseError>;
